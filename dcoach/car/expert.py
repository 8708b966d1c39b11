"""The Car Racing expert: a controller on the true state (the track's waypoints, the car's pose and
velocity), the simulated teacher's oracle. Steering by pure pursuit on a point ahead on the track;
gas and brake from a speed profile that slows for the curvature ahead.

Pure functions of the world's state, so that the teacher's action is the same on a replay.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dcoach.errors import ConfigError


@dataclass(frozen=True)
class ExpertConfig:
    """The expert's gains and speed profile (lengths in the track's units, speeds in units/s)."""

    lookahead: float = 6.0
    """Lookahead at standstill [track units]. Of pure pursuit; a tile is about 6.7 units long."""
    lookahead_per_speed: float = 0.25
    """Lookahead added per unit of speed [s]. A faster car aims further ahead."""
    steer_gain: float = 1.0
    """Steering per radian of heading error. The heading error is toward the lookahead point."""
    top_speed: float = 60.0
    """Target speed on a straight [units/s]."""
    corner_speed: float = 50.0
    """Target speed in the sharpest corners [units/s]."""
    curvature_scale: float = 1.0
    """Heading change [rad] that means corner_speed. The target speed falls linearly from top_speed as
    the largest heading change over the preview grows, and stays at corner_speed from this change on."""
    preview: float = 15.0
    """Curve preview distance [track units]. How far ahead the speed profile looks for curves, plus
    preview_per_speed per unit of speed as a braking distance."""
    preview_per_speed: float = 0.6
    """Preview added per unit of speed [s]."""
    slide_error: float = 0.6
    """No gas above this heading error [rad]. Measured toward the lookahead point: gas then only spins
    the rear-wheel drive car round."""
    speed_gain: float = 0.1
    """Gas or brake per unit/s off the target speed. Gas below the target, brake above it."""
    max_brake: float = 0.8
    """The most brake the expert applies. At 0.9 and more the wheels lock."""

    def __post_init__(self) -> None:
        for name in ("lookahead", "steer_gain", "top_speed", "corner_speed", "curvature_scale", "preview",
                     "slide_error", "speed_gain", "max_brake"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"expert {name} must be > 0, got {getattr(self, name)}")
        if self.corner_speed > self.top_speed:
            raise ConfigError(f"expert corner_speed {self.corner_speed} must not exceed top_speed {self.top_speed}")


class TrackGeometry:
    """A closed track's centre line: waypoints (N, 2) [track units], the distance along the track
    at each (N,), and the heading of each segment (N,) [rad]."""

    def __init__(self, track: list[tuple[float, float, float, float]]):
        self.points = np.array([(x, y) for _, _, x, y in track], dtype=np.float64)
        segments = np.roll(self.points, -1, axis=0) - self.points  # segment i runs from point i to i + 1
        self.lengths = np.linalg.norm(segments, axis=1)
        self.headings = np.arctan2(segments[:, 1], segments[:, 0])
        self.mean_length = float(np.mean(self.lengths))

    def __len__(self) -> int:
        return len(self.points)

    def nearest(self, position: np.ndarray) -> int:
        """Index of the waypoint nearest `position` (2,)."""
        return int(np.argmin(np.sum((self.points - position) ** 2, axis=1)))

    def ahead(self, index: int, distance: float) -> int:
        """Index of the waypoint about `distance` [track units] past waypoint `index`."""
        return (index + max(1, round(distance / self.mean_length))) % len(self)

    def turning_ahead(self, index: int, distance: float) -> float:
        """The largest heading change [rad] between the segment at `index` and those within
        `distance` ahead: how sharp the coming curve is."""
        steps = max(1, round(distance / self.mean_length))
        ahead = self.headings[(index + np.arange(steps + 1)) % len(self)]
        change = np.angle(np.exp(1j * (ahead - ahead[0])))  # wrapped to (-pi, pi]
        return float(np.max(np.abs(change)))


def wrap_angle(angle: float) -> float:
    """An angle [rad] wrapped to (-pi, pi]."""
    return math.atan2(math.sin(angle), math.cos(angle))


def expert_action(config: ExpertConfig, track: TrackGeometry, position: np.ndarray, forward: np.ndarray,
                  velocity: np.ndarray) -> np.ndarray:
    """The expert's action [steer, gas, brake] (3,) float32 for the car at `position` (2,) facing
    the unit vector `forward` (2,) with `velocity` (2,) [units/s]."""
    speed = float(np.linalg.norm(velocity))
    index = track.nearest(position)
    target = track.points[track.ahead(index, config.lookahead + config.lookahead_per_speed * speed)]
    to_target = target - position
    # Heading error toward the target, counter-clockwise positive: the action's steer is +1 for right.
    error = wrap_angle(math.atan2(to_target[1], to_target[0]) - math.atan2(forward[1], forward[0]))
    steer = float(np.clip(-config.steer_gain * error, -1.0, 1.0))

    turning = track.turning_ahead(index, config.preview + config.preview_per_speed * speed)
    sharpness = min(1.0, turning / config.curvature_scale)
    target_speed = config.top_speed - (config.top_speed - config.corner_speed) * sharpness
    gap = target_speed - speed
    # A rear-wheel drive car spins when it is given gas while steering hard: less gas the harder it steers.
    gas = float(np.clip(config.speed_gain * gap, 0.0, 1.0)) * (1.0 - 0.5 * abs(steer))
    if abs(error) > config.slide_error:
        gas = 0.0
    brake = float(np.clip(-config.speed_gain * gap, 0.0, config.max_brake))
    return np.array([steer, gas, brake], dtype=np.float32)


__all__ = ["ExpertConfig", "TrackGeometry", "expert_action", "wrap_angle"]
