"""Smooth random paths for objects that move over the table."""

from __future__ import annotations

import math

import numpy as np


class SmoothRandomPath:
    """A point moving at constant speed that steers toward random waypoints with a bounded turn rate.

    Its heading turns at most speed / turn_radius [rad/s], so the path has no corners; a new
    waypoint, drawn uniformly in the bounds at least 3 turn radii away, replaces one that is reached.
    """

    def __init__(self, low: np.ndarray, high: np.ndarray, speed: float, turn_radius: float,
                 rng: np.random.Generator):
        self.low = np.asarray(low, dtype=np.float64)
        self.high = np.asarray(high, dtype=np.float64)
        self.speed = float(speed)
        self.turn_radius = float(turn_radius)
        self.rng = rng
        self.position = rng.uniform(self.low, self.high)
        self.heading = rng.uniform(-math.pi, math.pi)
        self.waypoint = self._new_waypoint()

    def _new_waypoint(self) -> np.ndarray:
        for _ in range(100):
            candidate = self.rng.uniform(self.low, self.high)
            if np.linalg.norm(candidate - self.position) > 3.0 * self.turn_radius:
                return candidate
        return candidate

    def advance(self, duration: float, substep: float = 0.05) -> np.ndarray:
        """Move along the path for `duration` [s]; returns the new position (2,) [m]."""
        steps = max(1, round(duration / substep))
        dt = duration / steps
        max_turn = self.speed / self.turn_radius * dt
        for _ in range(steps):
            offset = self.waypoint - self.position
            if np.linalg.norm(offset) < self.turn_radius:
                self.waypoint = self._new_waypoint()
                offset = self.waypoint - self.position
            wanted = math.atan2(offset[1], offset[0])
            turn = (wanted - self.heading + math.pi) % (2.0 * math.pi) - math.pi
            self.heading += float(np.clip(turn, -max_turn, max_turn))
            step = self.speed * dt * np.array([math.cos(self.heading), math.sin(self.heading)])
            self.position = np.clip(self.position + step, self.low, self.high)
        return self.position.copy()
