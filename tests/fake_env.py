"""A tiny image environment with no MuJoCo, for learner tests: find the bright square."""

from __future__ import annotations

import gymnasium as gym
import numpy as np


class SquareEnv(gym.Env):
    """32x32x3 images of a white 6x6 square on grey at a random place; the oracle's action is
    the square's centre in [-1, 1]^2 (x right, y up). A new random place every step."""

    SIZE = 32
    SQUARE = 6
    # What a session needs of an environment beyond gymnasium's API (dcoach.session.TeachableEnv).
    control_period = 0.1
    home_action = np.zeros(2, dtype=np.float32)
    replayable = True
    episodic_success = False

    def device_report(self) -> None:
        return None

    def __init__(self):
        self.observation_space = gym.spaces.Box(0, 255, (self.SIZE, self.SIZE, 3), np.uint8)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.corner = np.zeros(2, dtype=int)

    def _observation(self) -> np.ndarray:
        image = np.full((self.SIZE, self.SIZE, 3), 60, dtype=np.uint8)
        row, col = self.corner
        image[row:row + self.SQUARE, col:col + self.SQUARE] = 255
        return image

    def _teacher_action(self) -> np.ndarray:
        span = self.SIZE - self.SQUARE
        x = self.corner[1] / span * 2 - 1
        y = 1 - self.corner[0] / span * 2
        return np.array([x, y], dtype=np.float32)

    def _info(self, action=None) -> dict:
        teacher = self._teacher_action()
        cost = 0.0 if action is None else float(np.linalg.norm(np.asarray(action) - teacher))
        return {"teacher_action": teacher, "cost": cost}

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.corner = self.np_random.integers(0, self.SIZE - self.SQUARE + 1, size=2)
        return self._observation(), self._info()

    def step(self, action):
        info = self._info(action)
        self.corner = self.np_random.integers(0, self.SIZE - self.SQUARE + 1, size=2)
        next_info = self._info()
        next_info["cost"] = info["cost"]
        return self._observation(), -info["cost"], False, False, next_info


class PointEnv(gym.Env):
    """A low-dimensional state env: the state (4,) float32 is a random point p in [-1, 1]^2 and a
    distractor q; the oracle's action is p. A new random state every step."""

    control_period = SquareEnv.control_period
    home_action = SquareEnv.home_action
    replayable = True
    episodic_success = False

    def device_report(self) -> None:
        return None

    def __init__(self):
        self.observation_space = gym.spaces.Box(-1.0, 1.0, (4,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.state = np.zeros(4, dtype=np.float32)

    def _info(self) -> dict:
        return {"teacher_action": self.state[:2].copy(), "cost": 0.0}

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.state = self.np_random.uniform(-1, 1, size=4).astype(np.float32)
        return self.state.copy(), self._info()

    def step(self, action):
        cost = float(np.linalg.norm(np.asarray(action) - self.state[:2]))
        self.state = self.np_random.uniform(-1, 1, size=4).astype(np.float32)
        info = self._info()
        info["cost"] = cost
        return self.state.copy(), -cost, False, False, info


def teach(agent, env: gym.Env | None = None, steps: int = 100, seed: int = 0) -> list[float]:
    """Algorithm 2's loop with a teacher who always answers (on SquareEnv unless `env` is given):
    the distance to the oracle's action, per step."""
    from dcoach import SimulatedTeacher, TeacherConfig
    env = env if env is not None else SquareEnv()
    teacher = SimulatedTeacher(TeacherConfig(alpha=1.0, tau=0.0), np.random.default_rng(seed))
    observation, info = env.reset(seed=seed)
    errors = []
    for _ in range(steps):
        action = agent.act(observation)
        h = teacher.feedback(action, info["teacher_action"], agent.step)
        next_observation, _, _, _, next_info = env.step(action)
        agent.learn(observation, action, h)
        errors.append(next_info["cost"])
        observation, info = next_observation, next_info
    return errors


class BoundedSquareEnv(SquareEnv):
    """SquareEnv with Car Racing's action bounds [-1, 1] x [0, 1] x [0, 1]: the oracle's action is
    the square's x, and its height y mapped onto [0, 1] twice, once each way ((y + 1) / 2, (1 - y) / 2)."""

    LOW = np.array([-1.0, 0.0, 0.0], dtype=np.float32)
    HIGH = np.array([1.0, 1.0, 1.0], dtype=np.float32)
    home_action = np.zeros(3, dtype=np.float32)

    def __init__(self):
        super().__init__()
        self.action_space = gym.spaces.Box(self.LOW, self.HIGH, dtype=np.float32)

    def _teacher_action(self) -> np.ndarray:
        x, y = super()._teacher_action()
        return np.array([x, (y + 1) / 2, (1 - y) / 2], dtype=np.float32)
