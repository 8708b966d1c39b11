"""The inverse kinematics of the actions: a normalised (linear, angular) command turned into the two
wheels' speeds of the differential drive, within the real robot's limits."""

from __future__ import annotations

import numpy as np

WHEEL_BASE = 0.102
"""Distance between the wheels' centres [m] (the Duckiebot's, gym-duckietown's `WHEEL_DIST`)."""
WHEEL_RADIUS = 0.0318
"""The wheels' radius [m]."""
MAX_WHEEL_SPEED = 27.0
"""The most a wheel turns [rad/s]: the motors' speed at full duty cycle (gym-duckietown's motor
constant k = 27), 0.86 m/s at the tyre."""
MAX_LINEAR_SPEED = 0.45
"""Forward speed of linear = 1 [m/s]: gym-duckietown's first robot speed, a fast Duckiebot on its
lane (about 0.8 tiles a second)."""
MAX_ANGULAR_SPEED = 5.0
"""Turn rate of angular = 1 [rad/s], counter-clockwise (left) positive: at full speed it turns on
a 9 cm radius, tighter than the 0.18 m of the lane's right curves."""


def wheel_speeds(action: np.ndarray) -> np.ndarray:
    """(left, right) wheel speeds (2,) [rad/s] for action (2,) = (linear, angular), each clipped to
    [-1, 1]: v = linear MAX_LINEAR_SPEED [m/s], w = angular MAX_ANGULAR_SPEED [rad/s],
    wheel = (v -+ w WHEEL_BASE / 2) / WHEEL_RADIUS. If a wheel would pass MAX_WHEEL_SPEED both are
    scaled down together, keeping the turn's radius (within the action box none does: 22.2 rad/s
    at most)."""
    linear, angular = np.clip(np.asarray(action, dtype=np.float64).reshape(2), -1.0, 1.0)
    v, w = linear * MAX_LINEAR_SPEED, angular * MAX_ANGULAR_SPEED
    speeds = np.array([v - w * WHEEL_BASE / 2, v + w * WHEEL_BASE / 2]) / WHEEL_RADIUS
    fastest = np.max(np.abs(speeds))
    return speeds * (MAX_WHEEL_SPEED / fastest) if fastest > MAX_WHEEL_SPEED else speeds


def body_speeds(wheels: np.ndarray) -> tuple[float, float]:
    """(v [m/s], w [rad/s]) of the body for (left, right) wheel speeds (2,) [rad/s] rolling
    without slip: the forward kinematics, wheel_speeds' inverse."""
    left, right = np.asarray(wheels, dtype=np.float64).reshape(2) * WHEEL_RADIUS
    return float((left + right) / 2), float((right - left) / WHEEL_BASE)


__all__ = ["MAX_ANGULAR_SPEED", "MAX_LINEAR_SPEED", "MAX_WHEEL_SPEED", "WHEEL_BASE", "WHEEL_RADIUS", "body_speeds",
           "wheel_speeds"]
