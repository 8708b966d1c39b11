"""Duckie Racing as a teachable environment: the Duckiebot on the loop road in MuJoCo, its onboard
camera as the observation, the paper's lane metric as the reward, the expert's action in every
step's info.

Observation: the onboard camera's 160x120 field (gym-duckietown's camera) rendered straight at
`image_size` square (the paper downsampled a 120x160x3 frame to 64x64x1: the same field, squashed
alike, for a fraction of the render's cost), grey unless `colour`. Actions [linear, angular] in
[-1, 1], turned into wheel speeds by dcoach.duckie.kinematics; 30 a second. Reward per step:
R = C v theta - D |d| with C = 100, D = 1 (the paper's), v the forward speed [m/s], theta the cosine
of the heading error to gamma, d the distance to gamma [m]. An episode starts at A or B (at random)
with noise, and ends off the road or after `episode_steps`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import gymnasium as gym
import mujoco
import numpy as np

from dcoach.duckie.expert import DuckieExpertConfig, expert_action
from dcoach.duckie.kinematics import WHEEL_RADIUS, wheel_speeds
from dcoach.duckie.scene import CAMERA_NAME, PHYSICS_STEPS_PER_FRAME, ROBOT_BODY, ROBOT_GROUP, WHEELS, build_scene
from dcoach.duckie.road_texture import WHITE_LINE_WIDTH, YELLOW_LINE_WIDTH
from dcoach.duckie.track import LANE_OFFSET, ROAD_HALF_WIDTH, TILE_SIZE, LaneCurve, LanePose
from dcoach.errors import ConfigError

FRAME_RATE = 30
"""Frames (and actions) a second: gym-duckietown's."""
SPEED_GAIN = 100.0
"""C of the paper's metric (per m/s of speed along gamma)."""
DISTANCE_GAIN = 1.0
"""D of the paper's metric (per metre off gamma)."""
START_TILES = {"A": 1, "B": 10}
"""The start points: the middle of these tiles of the loop (A on the south straight heading east,
B on the north straight heading west, just past the S-bend)."""
FULL_FRAME = (120, 160)
"""(height, width) of the onboard camera's frame [px], for viewing."""
RIGHT_LANE = (-(ROAD_HALF_WIDTH - WHITE_LINE_WIDTH - LANE_OFFSET), LANE_OFFSET - YELLOW_LINE_WIDTH / 2)
"""The right lane's extent in d [m] (-0.128, 0.105): from the right white line's inner edge to the
yellow centre line's right edge, relative to gamma."""
ACTION_LOW = np.array([-1.0, -1.0], dtype=np.float32)
ACTION_HIGH = np.array([1.0, 1.0], dtype=np.float32)
"""Bounds of [linear, angular]: linear +1 full speed ahead, angular +1 full turn left."""


@dataclass(frozen=True)
class DuckieConfig:
    """The Duckie Racing environment's settings."""

    image_size: int = 64
    """Side of the square image the policy sees [px]. The camera's 4:3 field is rendered at this size."""
    colour: bool = False
    """Colour images; grey otherwise, as the paper. Colour: (H, W, 3); grey: (H, W, 1)."""
    episode_steps: int = 1000
    """Frames after which an episode is truncated. The paper's 1000; 30 frames a second."""
    start_offset_noise: float = 0.03
    """Start noise across the lane [m]. The start is off gamma by a draw uniform in +-this."""
    start_heading_noise: float = 0.2
    """Start noise of the heading [rad]. Uniform in +-this about gamma's tangent."""
    start_along_noise: float = 0.1
    """Start noise along the lane [m]. Uniform in +-this about the middle of A's or B's tile."""
    off_road_margin: float = 0.0
    """How far off the road the centre may go [m]. The centre is the robot's axle midpoint, the
    road's edge the white line's outer edge (0: the episode ends once the centre leaves the road)."""

    def __post_init__(self) -> None:
        if not 16 <= self.image_size <= 256:
            raise ConfigError(f"image_size must lie in [16, 256] px, got {self.image_size}")
        if self.episode_steps < 1:
            raise ConfigError(f"episode_steps must be >= 1, got {self.episode_steps}")
        for name, most in (("start_offset_noise", 0.1), ("start_heading_noise", 1.0),
                           ("start_along_noise", TILE_SIZE / 2), ("off_road_margin", 0.2)):
            if not 0.0 <= getattr(self, name) <= most:
                raise ConfigError(f"{name} must lie in [0, {most}], got {getattr(self, name)}")


def lane_reward(speed: float, pose: LanePose) -> float:
    """The paper's step reward R = C v theta - D |d| for forward `speed` [m/s] at `pose`."""
    return SPEED_GAIN * speed * pose.theta - DISTANCE_GAIN * abs(pose.d)


def in_lane(pose: LanePose) -> bool:
    """Whether the robot's centre lies in the right lane (`RIGHT_LANE`) heading along it (theta > 0):
    the lane-keeping figure beside the paper's return, which a weaving or wrong-lane driver at
    full speed scores almost as well as the expert (docs/duckie.md, the metric)."""
    return bool(RIGHT_LANE[0] <= pose.d <= RIGHT_LANE[1] and pose.theta > 0)


class DuckieRacingEnv(gym.Env):
    """Duckie Racing for a teaching session (dcoach.session.TeachableEnv): observations (S, S, 1)
    uint8 grey (or (S, S, 3) colour) from the onboard camera, actions [linear, angular] (2,) float32
    in [-1, 1] (clipped to them), info['teacher_action'] the expert's action (2,) for the
    observation returned, the lane pose (d, theta, s), the speed v and whether the robot is in the
    right lane (in_lane, the lane-keeping figure). No info['cost']: the task's figure is the
    episode's return."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": FRAME_RATE}

    control_period = 1.0 / FRAME_RATE
    """One action a frame [s]."""
    replayable = True
    episodic_success = False
    action_names = ("linear", "angular")
    """What each action dimension is (recordings name their series so)."""

    def __init__(self, config: DuckieConfig = DuckieConfig(), expert: DuckieExpertConfig = DuckieExpertConfig(),
                 render_mode: str | None = None, camera: bool = True):
        """camera False: no image is rendered (the observation is black), for state-only
        measurements of the expert and of controllers."""
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ConfigError(f"render_mode must be one of None, {', '.join(self.metadata['render_modes'])}; "
                              f"got {render_mode!r}")
        self.config, self.expert, self.render_mode, self.camera = config, expert, render_mode, camera
        self.curve = LaneCurve()
        self.model = build_scene(self.curve, FRAME_RATE)
        self.data = mujoco.MjData(self.model)
        self.free_qpos = self.model.joint("floating").qposadr[0]
        self.free_qvel = self.model.joint("floating").dofadr[0]
        self.actuators = np.array([self.model.actuator(name).id for name in WHEELS])
        self.body = self.model.body(ROBOT_BODY).id
        size = config.image_size
        self.observation_space = gym.spaces.Box(0, 255, (size, size, 3 if config.colour else 1), np.uint8)
        self.action_space = gym.spaces.Box(ACTION_LOW, ACTION_HIGH, dtype=np.float32)
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}
        self._onboard_view = mujoco.MjvOption()
        self._onboard_view.geomgroup[ROBOT_GROUP] = 0  # the camera is inside the robot's housing
        self.pose: LanePose | None = None
        self.steps = 0
        self.start = "A"

    @property
    def home_action(self) -> np.ndarray:
        """No speed, no turn: the robot stands still."""
        return np.zeros(2, dtype=np.float32)

    def device_report(self) -> None:
        return None

    # -- the state ---------------------------------------------------------------------------------
    def robot_pose(self) -> tuple[float, float, float]:
        """(x [m], y [m], yaw [rad]) of the robot's axle midpoint, yaw counter-clockwise from east."""
        x, y = self.data.xpos[self.body][:2]
        rotation = self.data.xmat[self.body].reshape(3, 3)
        return float(x), float(y), math.atan2(rotation[1, 0], rotation[0, 0])

    def forward_speed(self) -> float:
        """The robot's speed along its heading [m/s] (negative backwards)."""
        _, _, yaw = self.robot_pose()
        velocity = self.data.qvel[self.free_qvel:self.free_qvel + 2]
        return float(math.cos(yaw) * velocity[0] + math.sin(yaw) * velocity[1])

    def place(self, x: float, y: float, yaw: float) -> None:
        """Put the robot at rest at (x, y) [m] heading yaw [rad], wheels on the floor."""
        mujoco.mj_resetData(self.model, self.data)
        address = self.free_qpos
        self.data.qpos[address:address + 3] = [x, y, WHEEL_RADIUS]
        self.data.qpos[address + 3:address + 7] = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
        mujoco.mj_forward(self.model, self.data)
        self.pose = self.curve.lane_pose(x, y, yaw)

    def teacher_action(self) -> np.ndarray:
        """The expert's action (2,) for the robot as it is now."""
        x, y, yaw = self.robot_pose()
        if self.pose is None:
            raise gym.error.ResetNeeded("call reset() before asking for the expert's action")
        return expert_action(self.expert, self.curve, x, y, yaw, self.forward_speed(), s=self.pose.s)

    # -- the camera --------------------------------------------------------------------------------
    def _renderer(self, height: int, width: int) -> mujoco.Renderer:
        if (height, width) not in self._renderers:
            # An offscreen buffer just this size renders fastest (shared/facts.md).
            model = self.model.__copy__()
            model.vis.global_.offwidth, model.vis.global_.offheight = width, height
            self._renderers[(height, width)] = mujoco.Renderer(model, height=height, width=width)
        return self._renderers[(height, width)]

    def camera_image(self, height: int, width: int) -> np.ndarray:
        """The onboard camera's whole field at (height, width, 3) uint8 (its intrinsics fix the
        field, so any size shows the 160x120 frame's)."""
        renderer = self._renderer(height, width)
        renderer.update_scene(self.data, camera=CAMERA_NAME, scene_option=self._onboard_view)
        return renderer.render()

    def observation(self) -> np.ndarray:
        """The policy's image (S, S, C) uint8."""
        size = self.config.image_size
        if not self.camera:
            return np.zeros(self.observation_space.shape, dtype=np.uint8)
        image = self.camera_image(size, size)
        if self.config.colour:
            return image
        return cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)[:, :, None]

    # -- gymnasium ---------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        config, rng = self.config, self.np_random
        self.start = str(rng.choice(sorted(START_TILES)))
        segment = self.curve.segments[START_TILES[self.start]]
        s = segment.s0 + segment.length / 2 + rng.uniform(-config.start_along_noise, config.start_along_noise)
        point, heading = self.curve.frame(s)
        offset = rng.uniform(-config.start_offset_noise, config.start_offset_noise)
        yaw = heading + rng.uniform(-config.start_heading_noise, config.start_heading_noise)
        self.place(point[0] - offset * math.sin(heading), point[1] + offset * math.cos(heading), yaw)
        self.steps = 0
        return self.observation(), self.info(0.0)

    def info(self, speed: float) -> dict:
        pose = self.pose
        return {"teacher_action": self.teacher_action(), "d": pose.d, "theta": pose.theta, "s": pose.s,
                "v": speed, "in_lane": in_lane(pose), "start": self.start}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        if self.pose is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        action = np.clip(np.asarray(action, dtype=np.float32).reshape(2), ACTION_LOW, ACTION_HIGH)
        self.data.ctrl[self.actuators] = wheel_speeds(action)
        mujoco.mj_step(self.model, self.data, nstep=PHYSICS_STEPS_PER_FRAME)
        self.steps += 1
        x, y, yaw = self.robot_pose()
        self.pose = self.curve.lane_pose(x, y, yaw)
        speed = self.forward_speed()
        reward = lane_reward(speed, self.pose)
        terminated = self.pose.road_distance > self.config.off_road_margin
        truncated = not terminated and self.steps >= self.config.episode_steps
        return self.observation(), float(reward), bool(terminated), bool(truncated), self.info(speed)

    def render(self) -> np.ndarray | None:
        """The onboard camera's 160x120 frame, for viewing (render_mode 'rgb_array')."""
        return self.camera_image(*FULL_FRAME) if self.render_mode == "rgb_array" else None

    def close(self) -> None:
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()


def make_env(config: DuckieConfig = DuckieConfig(), task: DuckieExpertConfig = DuckieExpertConfig(),
             render_mode: str | None = None, backend=None) -> DuckieRacingEnv:
    """The Duckie Racing environment (what gymnasium.make('dcoach/DuckieRacing-v0') builds). task:
    the expert's settings; backend must be None (it runs in simulation only)."""
    if backend is not None:
        raise ConfigError("Duckie Racing runs in simulation only: no --backend real")
    return DuckieRacingEnv(config, task, render_mode=render_mode)


make_env.metadata = DuckieRacingEnv.metadata  # gymnasium.make reads its render modes off the entry point

__all__ = ["ACTION_HIGH", "ACTION_LOW", "DISTANCE_GAIN", "DuckieConfig", "DuckieRacingEnv", "FRAME_RATE",
           "RIGHT_LANE", "SPEED_GAIN", "START_TILES", "in_lane", "lane_reward", "make_env"]
