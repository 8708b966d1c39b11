"""The Duckie Racing expert, the simulated teacher's oracle: pure pursuit on gamma with the speed
held at what the curve ahead allows; and the hand-tuned lane controller it is measured against.

Pure functions of the robot's state (pose and speed) and the curve, so that the teacher's action
is the same on a replay.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dcoach.duckie.kinematics import MAX_ANGULAR_SPEED, MAX_LINEAR_SPEED
from dcoach.duckie.track import LaneCurve, wrap
from dcoach.errors import ConfigError


@dataclass(frozen=True)
class DuckieExpertConfig:
    """The expert's gains and speed profile (lengths in m, speeds in m/s)."""

    lookahead: float = 0.12
    """Pure pursuit's lookahead at standstill [m]. Along gamma from the closest point."""
    lookahead_per_speed: float = 0.1
    """Lookahead added per m/s of speed [s]."""
    cruise_speed: float = 0.45
    """Target speed on a straight [m/s]. 0.45 is linear = 1, the robot's top speed."""
    lateral_acceleration: float = 1.2
    """The most sideways acceleration in a curve [m/s^2]. The target speed is at most
    sqrt(this / curvature) over the preview."""
    preview: float = 0.2
    """Curvature preview along gamma [m]. How far ahead the speed profile looks for curves."""

    def __post_init__(self) -> None:
        for name in ("lookahead", "cruise_speed", "lateral_acceleration", "preview"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"expert {name} must be > 0, got {getattr(self, name)}")
        if self.lookahead_per_speed < 0:
            raise ConfigError(f"expert lookahead_per_speed must be >= 0, got {self.lookahead_per_speed}")


def expert_action(config: DuckieExpertConfig, curve: LaneCurve, x: float, y: float, yaw: float,
                  speed: float, s: float | None = None) -> np.ndarray:
    """The expert's action [linear, angular] (2,) float32 in [-1, 1] for the robot at (x, y) [m]
    heading yaw [rad] at forward speed [m/s]: it steers on the arc through a point of gamma
    `lookahead` + speed x `lookahead_per_speed` ahead of the closest one (pure pursuit). s: the
    closest point's arc length [m], if known (`LaneCurve.lane_pose`)."""
    if s is None:
        s = curve.lane_pose(x, y, yaw).s
    sharpest = max(abs(curve.curvature(s + step)) for step in np.linspace(0.0, config.preview, 5))
    target_speed = min(config.cruise_speed, math.sqrt(config.lateral_acceleration / sharpest)) if sharpest > 0 \
        else config.cruise_speed
    target = curve.point(s + config.lookahead + config.lookahead_per_speed * max(speed, 0.0))
    dx, dy = target[0] - x, target[1] - y
    ahead = math.cos(yaw) * dx + math.sin(yaw) * dy
    left = -math.sin(yaw) * dx + math.cos(yaw) * dy
    curvature = 2.0 * left / max(ahead * ahead + left * left, 1e-9)
    if ahead <= 0:  # facing away from the target: turn toward it on the spot, slowly
        target_speed = 0.0
        angular = math.copysign(1.0, left)
    else:
        angular = target_speed * curvature / MAX_ANGULAR_SPEED
    return np.clip(np.array([target_speed / MAX_LINEAR_SPEED, angular]), -1.0, 1.0).astype(np.float32)


@dataclass(frozen=True)
class LaneControllerGains:
    """A hand-tuned lane controller's gains (gym-duckietown's basic_control example: steering from
    the distance to the lane and the heading error, at a fixed speed)."""

    speed: float = 1.0
    """Its linear command (fixed) in [-1, 1]."""
    distance_gain: float = 10.0
    """Angular command per metre off gamma [1/m]."""
    heading_gain: float = 2.0
    """Angular command per radian of heading error [1/rad]."""


def lane_controller_action(gains: LaneControllerGains, curve: LaneCurve, x: float, y: float, yaw: float
                           ) -> np.ndarray:
    """[linear, angular] (2,) float32 of the hand-tuned controller: angular = -distance_gain d -
    heading_gain (yaw - gamma's heading), linear fixed."""
    pose = curve.lane_pose(x, y, yaw)
    _, heading = curve.frame(pose.s)
    angular = -gains.distance_gain * pose.d - gains.heading_gain * wrap(yaw - heading)
    return np.clip(np.array([gains.speed, angular]), -1.0, 1.0).astype(np.float32)


__all__ = ["DuckieExpertConfig", "LaneControllerGains", "expert_action", "lane_controller_action"]
