"""The arm's gymnasium environment: image observations, Cartesian actions, the paper's cost.

One environment serves every task: a task (an `ArmTask`) supplies the scene file, places and
moves the objects, and knows the oracle's action. The env turns actions into end-effector
targets, runs mink IK, steps the backend and renders the overhead camera.
"""

from __future__ import annotations

import functools
import math
import sys
import time
from dataclasses import dataclass, field
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import mujoco
import numpy as np

from dcoach.arm.backend import Backend
from dcoach.arm.clutter import SCENES, Clutter, add_clutter, clutter_generator
from dcoach.arm.cost import image_distance_cost
from dcoach.arm.ik import ArmIK, IKConfig
from dcoach.arm.model import ARM_PREFIX, EE_SITE, JOINT_NAMES, OBJECT_BODY, ArmScene, load_scene
from dcoach.arm.sim import FULL_FRAME, SimBackend
from dcoach.arm.workspace import Workspace
from dcoach.errors import ActionError, ConfigError, DeviceError
from dcoach.pacing import Pacer

if TYPE_CHECKING:
    from dcoach.arm.suite.base import ArmTask


OBSERVATIONS = ("image", "state")
"""Observation kinds: the overhead image, or the low-dimensional state (see `ArmEnv`)."""
STATE_POSITION_BOUND = 1.5
"""The state's positions (normalised workspace axes, unclipped) are bounded by +-this in the
observation space: the arm cannot reach farther than half a workspace beyond its edges."""


@dataclass(frozen=True)
class EnvConfig:
    """Settings shared by every arm task."""

    obs: str = "image"
    """The policy's observation: image or state. image: the overhead camera, uint8 H x W x 3; state:
    float32, 3 joint angles [rad], the end effector's x, y and the object's x, y in normalised image
    axes."""
    obs_height: int = 64
    """Height of the policy's image [px]."""
    obs_width: int = 64
    """Width of the policy's image [px]."""
    control_hz: float = field(default=10.0, metadata={"flag": "--hz"})
    """Control rate: actions per simulated second. In Hz: one action every 1 / control_hz seconds of
    simulated time."""
    episode_seconds: float = 30.0
    """Episode length in simulated time [s]."""
    scene: str = "plain"
    """The scene: plain, or cluttered (random looks). Cluttered keeps the task, its cost and its
    teacher, and draws per episode how it looks: the table and the workspace plain, checkered or
    grained in a random muted colour, the scene light and the headlight varied in direction, intensity
    and colour, the camera moved by up to 3 mm and 0.3 deg, and 2 or 3 flat shapes in colours other
    than the object's red and the marker's blue gliding over the workspace below the objects. In
    simulation only (dcoach/arm/clutter.py)."""
    ik: IKConfig = field(default_factory=IKConfig)
    """The differential IK's settings."""

    def __post_init__(self) -> None:
        if self.obs not in OBSERVATIONS:
            raise ConfigError(f"unknown observation {self.obs!r}; allowed: {', '.join(OBSERVATIONS)}")
        if self.scene not in SCENES:
            raise ConfigError(f"unknown scene {self.scene!r}; allowed: {', '.join(SCENES)}")
        # At most the camera's full frame: the policy's image is a view of it (and MuJoCo's
        # offscreen buffer fails far beyond it).
        if not (8 <= self.obs_height <= FULL_FRAME[0] and 8 <= self.obs_width <= FULL_FRAME[1]):
            raise ConfigError(f"obs_height must lie in 8..{FULL_FRAME[0]} px and obs_width in 8..{FULL_FRAME[1]} px "
                              f"(at most the camera's full frame), got {self.obs_height}x{self.obs_width}")
        if not (math.isfinite(self.control_hz) and self.control_hz > 0):
            raise ConfigError(f"control_hz must be a positive number of Hz, got {self.control_hz}")
        if not (math.isfinite(self.episode_seconds) and self.episode_seconds > 0):
            raise ConfigError(f"episode_seconds must be a positive number of seconds, got {self.episode_seconds}")

    @property
    def period(self) -> float:
        """Control period [s]."""
        return 1.0 / self.control_hz

    @property
    def episode_steps(self) -> int:
        """Control steps per episode."""
        return max(1, round(self.episode_seconds * self.control_hz))


class ArmEnv(gym.Env):
    """A 3-DoF arm seen from above, taught through normalised end-effector targets.

    Observation: the overhead image, uint8 (obs_height, obs_width, 3); or with config.obs 'state'
    a float32 vector (7,): the joint angles base_yaw, shoulder, elbow [rad], then the end effector's
    x, y and the object's x, y as (xy - workspace.center) / workspace.half_extent (image axes as the
    action, not clipped), bounded by the joint limits and +-STATE_POSITION_BOUND.
    Action: Box(-1, 1, (2,)), the end-effector target in image axes (+x right, +y up), mapped onto
    the workspace; values outside [-1, 1] are clipped, NaN or infinite values raise ActionError.
    Reward: minus the cost. info: cost, teacher_action (2,), ee_px and object_px (2,) [full-frame px].
    """

    camera_name = "overhead"
    """The camera the image observation comes from (a dataset's observation.images.overhead)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": EnvConfig.control_hz}
    """gymnasium's render metadata: with it, gymnasium.make adds its own wrappers for render_mode
    'human' (a window) and 'rgb_array_list' (frames collected); render_fps is the control rate."""

    def __init__(self, task: "ArmTask", config: EnvConfig = EnvConfig(), render_mode: str | None = None,
                 backend: Callable[[ArmScene, float], Any] | None = None):
        """backend(scene, ee_height) makes the backend (default: the MuJoCo simulation); a real
        arm's (dcoach.arm.real.RealBackend) offers the same surface."""
        if render_mode not in (None, "rgb_array"):
            raise ConfigError(f"render_mode must be None or 'rgb_array', got {render_mode!r}; for 'human' (a window) "
                              "or 'rgb_array_list', make the env with gymnasium.make(..., render_mode=...), which "
                              "adds gymnasium's wrapper for it")
        self.task = task
        self.config = config
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": config.control_hz}
        cluttered = config.scene == "cluttered"
        self.scene: ArmScene = load_scene(task.scene_file, edit=add_clutter if cluttered else None)
        self.backend: Backend = SimBackend(self.scene) if backend is None else backend(self.scene, task.ee_height)
        """The simulation, or the real arm (then `backend.simulated` is False)."""
        if cluttered and not self.backend.simulated:
            self.backend.close()
            raise ConfigError("the cluttered scene exists in simulation only: a real arm's scene is what its camera "
                              "sees; use --scene plain with a real arm")
        self.workspace = Workspace.from_model(self.scene.model, task.ee_height)
        self.clutter: Clutter | None = Clutter(self.scene.model, self.workspace) if cluttered else None
        """The cluttered scene's looks and distractors (None in the plain scene)."""
        self._clutter_rng: np.random.Generator | None = None
        task.bind(self.scene, self.workspace)
        self.ik = ArmIK(self.scene.arm_model, self.scene.home_q, config.ik)
        limits = np.array([self.scene.model.joint(ARM_PREFIX + name).range for name in JOINT_NAMES])
        bound = np.full(4, STATE_POSITION_BOUND)
        self.state_space = gym.spaces.Box(np.concatenate([limits[:, 0], -bound]).astype(np.float32),
                                          np.concatenate([limits[:, 1], bound]).astype(np.float32),
                                          (len(JOINT_NAMES) + 4,), np.float32)
        """The bounds of `state()`, whatever the policy observes."""
        if config.obs == "state":
            self.observation_space = self.state_space
        else:
            self.observation_space = gym.spaces.Box(0, 255, (config.obs_height, config.obs_width, 3), np.uint8)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.steps = 0

    @functools.cached_property
    def home_action(self) -> np.ndarray:
        """The action (2,) whose target is where the end effector is at the home keyframe."""
        data = mujoco.MjData(self.scene.arm_model)
        data.qpos[:] = self.scene.home_q
        mujoco.mj_kinematics(self.scene.arm_model, data)
        return self.workspace.point_to_action(self.scene.arm_to_world(data.site(EE_SITE).xpos))

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self.backend.reset(self.scene.home_q)
        self.ik.reset(self.backend.joint_positions())
        if self.backend.simulated:  # a real world's objects are where they are
            self.task.reset(self.backend, self.workspace, self.np_random)
            if self.clutter is not None:
                # Its own generator, seeded with each seed given and continued otherwise: the task's
                # draws stay the plain scene's under the same seed.
                if seed is not None or self._clutter_rng is None:
                    self._clutter_rng = clutter_generator(self.np_random)
                self.clutter.reset(self.backend, self._clutter_rng)
        else:
            self._wait_for_the_world()
        self.steps = 0
        return self._observation(), self._info()

    def _wait_for_the_world(self, timeout: float = 60.0) -> None:
        """A real arm's episode starts once the task's world is ready again (a pushed-out puck put
        back on the table, by a person or the emulator)."""
        deadline = time.monotonic() + timeout
        told = False
        while self.task.terminated(self.backend):
            if not told:
                print("waiting for the object to be put back in the workspace", file=sys.stderr, flush=True)
                told = True
            if time.monotonic() > deadline:
                raise DeviceError(f"the object was not back in the workspace within {timeout:g} s")
            time.sleep(0.1)
            self.backend.sense()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (2,):
            raise ActionError(f"action must have shape (2,) (x, y in [-1, 1]), got shape {action.shape}")
        if not np.all(np.isfinite(action)):
            raise ActionError(f"action must be finite numbers in [-1, 1], got {action.tolist()}")
        target = self.workspace.action_to_point(np.clip(action, -1.0, 1.0))
        q_target = self.ik.solve(self.scene.world_to_arm(target), self.config.period)
        self.backend.command(q_target)
        if self.backend.simulated:
            self.task.before_physics(self.backend, self.config.period)
            if self.clutter is not None:
                self.clutter.before_physics(self.backend, self.config.period)
        self.backend.advance(self.config.period)
        self.steps += 1
        info = self._info()
        terminated = bool(self.task.terminated(self.backend))
        truncated = self.steps >= self.config.episode_steps
        return self._observation(), -info["cost"], terminated, truncated, info

    def target_px(self, action: np.ndarray) -> np.ndarray:
        """Where the end-effector target that `action` (2,) sets appears in the full frame (2,) [px]."""
        return self.backend.camera.project(self.workspace.action_to_point(np.clip(action, -1.0, 1.0)))

    def _observation(self) -> np.ndarray:
        if self.config.obs == "state":
            return self.state()
        return self.backend.observation(self.config.obs_height, self.config.obs_width)

    def state(self) -> np.ndarray:
        """The low-dimensional observation (7,) float32 (see the class docstring), clipped to
        `state_space` (a joint may overshoot its limit by a hair in the physics)."""
        workspace = self.workspace
        ee = (self.backend.ee_position()[:2] - workspace.center) / workspace.half_extent
        target = (self.backend.body_position(OBJECT_BODY)[:2] - workspace.center) / workspace.half_extent
        state = np.concatenate([self.backend.joint_positions(), ee, target]).astype(np.float32)
        return np.clip(state, self.state_space.low, self.state_space.high)

    def _info(self) -> dict[str, Any]:
        camera = self.backend.camera
        ee_px, object_px = self.backend.ee_px(), self.backend.object_px()
        info = {
            "cost": image_distance_cost(ee_px, object_px, camera.width, camera.height),
            "teacher_action": self.workspace.point_to_action(self.task.teacher_target(self.backend)),
            "ee_px": ee_px,
            "object_px": object_px,
        }
        info.update(self.task.info(self.backend))
        return info

    @property
    def control_period(self) -> float:
        """Time between two actions [s] (dcoach.session.contract.TeachableEnv)."""
        return self.config.period

    @property
    def episodic_success(self) -> bool:
        """Whether the task's episodes can end in success (info['success'])."""
        return self.task.episodic_success

    def device_report(self) -> dict | None:
        """The real arm's bus, camera and I/O figures; None in simulation."""
        return self.backend.report()

    @property
    def paces_itself(self) -> bool:
        """Whether a step takes the control period of real time (the real arm; see dcoach.pacing.SelfPaced)."""
        return self.backend.paces_itself

    @property
    def pacer(self) -> Pacer | None:
        """The real arm's pacer (None in simulation, and before the first step)."""
        return self.backend.pacer

    @property
    def replayable(self) -> bool:
        """Whether an episode can be rebuilt by replaying its actions (in simulation only)."""
        return self.backend.simulated

    def render(self) -> np.ndarray | None:
        """The overhead camera's full frame (480, 640, 3) uint8 with render_mode 'rgb_array'."""
        if self.render_mode != "rgb_array":
            return None
        return self.backend.full_frame()

    def close(self) -> None:
        self.backend.close()
