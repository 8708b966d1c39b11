"""The action mapping: normalised end-effector targets in [-1, 1]^2 <-> points on the table."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from dcoach.arm.model import WORKSPACE_GEOM


@dataclass(frozen=True)
class Workspace:
    """A rectangle of the table plane, in image axes (+x right, +y up in the overhead image)."""

    center: np.ndarray
    """(2,) the rectangle's centre in world x, y [m]."""
    half_extent: np.ndarray
    """(2,) half its width and height [m]: the point an action of +-1 reaches."""
    height: float
    """World z of the end-effector target [m]."""

    @classmethod
    def from_model(cls, model: mujoco.MjModel, height: float) -> "Workspace":
        """The workspace drawn in the scene as the geom named WORKSPACE_GEOM."""
        geom = model.geom(WORKSPACE_GEOM)
        return cls(center=geom.pos[:2].copy(), half_extent=geom.size[:2].copy(), height=height)

    def action_to_point(self, action: np.ndarray) -> np.ndarray:
        """A normalised action (2,) in [-1, 1] -> the world target (3,) [m]."""
        xy = self.center + np.asarray(action, dtype=np.float64) * self.half_extent
        return np.array([xy[0], xy[1], self.height])

    def point_to_action(self, point: np.ndarray) -> np.ndarray:
        """A world point (2,) or (3,) [m] -> the normalised action (2,) reaching it, clipped to [-1, 1]."""
        action = (np.asarray(point, dtype=np.float64)[:2] - self.center) / self.half_extent
        return np.clip(action, -1.0, 1.0).astype(np.float32)
