"""The MuJoCo scene as rerun 3D primitives: each body an entity, its geoms logged once in its frame.

Shapes, sizes, colours and the geoms' poses within their bodies are static; each step only the
moving bodies' poses (a translation and a quaternion each) change.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import rerun as rr

# Geom groups MuJoCo shows by default; group 3 holds the collision geoms.
VISIBLE_GROUPS = (0, 1, 2)
SHAPES = {int(mujoco.mjtGeom.mjGEOM_BOX): "boxes", int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsules",
          int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinders", int(mujoco.mjtGeom.mjGEOM_SPHERE): "spheres"}


def xyzw(wxyz: np.ndarray) -> np.ndarray:
    """Quaternions (..., 4) from MuJoCo's w, x, y, z order to rerun's x, y, z, w."""
    return np.asarray(wxyz)[..., [1, 2, 3, 0]]


def shape_archetype(shape: str, model: mujoco.MjModel, ids: np.ndarray):
    """The geoms `ids` (all of one shape) posed in their body's frame, with sizes and colours."""
    sizes = model.geom_size[ids]
    positions = model.geom_pos[ids]
    quaternions = xyzw(model.geom_quat[ids])
    rgba = np.array([model.mat_rgba[model.geom_matid[g]] if model.geom_matid[g] >= 0 else model.geom_rgba[g]
                     for g in ids])
    colors = (rgba * 255).astype(np.uint8)
    if shape == "boxes":
        return rr.Boxes3D(centers=positions, half_sizes=sizes, quaternions=quaternions, colors=colors,
                          fill_mode="solid")
    if shape == "spheres":
        return rr.Ellipsoids3D(centers=positions, half_sizes=np.repeat(sizes[:, :1], 3, axis=1), colors=colors,
                               fill_mode="solid")
    if shape == "cylinders":
        return rr.Cylinders3D(centers=positions, lengths=2 * sizes[:, 1], radii=sizes[:, 0],
                              quaternions=quaternions, colors=colors, fill_mode="solid")
    # rerun's capsule starts at its translation and runs along its +z axis.
    axes = np.empty((len(ids), 9))
    for row, q in zip(axes, model.geom_quat[ids]):
        mujoco.mju_quat2Mat(row, q)
    starts = positions - axes.reshape(-1, 3, 3)[:, :, 2] * sizes[:, 1:2]
    return rr.Capsules3D(translations=starts, lengths=2 * sizes[:, 1], radii=sizes[:, 0],
                         quaternions=quaternions, colors=colors)


@dataclass
class SceneGeometry:
    """The visible geoms of a model, grouped by body."""

    model: mujoco.MjModel
    body_ids: np.ndarray
    """Bodies other than the world that carry visible geoms (B,)."""

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> "SceneGeometry":
        bodies = sorted({int(model.geom_bodyid[g]) for g in range(model.ngeom) if cls.visible(model, g)} - {0})
        return cls(model=model, body_ids=np.array(bodies, dtype=int))

    @staticmethod
    def visible(model: mujoco.MjModel, geom: int) -> bool:
        """Whether a geom is drawn: a supported shape, in a default-visible group, not transparent."""
        return (int(model.geom_type[geom]) in SHAPES and model.geom_group[geom] in VISIBLE_GROUPS
                and model.geom_rgba[geom, 3] > 0)

    def body_entity(self, prefix: str, body: int) -> str:
        name = self.model.body(body).name or f"body{body}"
        return f"{prefix}/{name.replace('/', '_')}"

    def log_static(self, recording: rr.RecordingStream, prefix: str) -> None:
        """Log every body's geoms once, in the body's frame (the world's in the world frame)."""
        model = self.model
        for body in [0, *self.body_ids]:
            path = self.body_entity(prefix, body) if body else f"{prefix}/world"
            for geom_type, shape in SHAPES.items():
                ids = np.array([g for g in range(model.ngeom) if model.geom_bodyid[g] == body
                                and model.geom_type[g] == geom_type and self.visible(model, g)], dtype=int)
                if len(ids):
                    recording.log(f"{path}/{shape}", shape_archetype(shape, model, ids), static=True)

    def body_poses(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """World positions (B, 3) [m] and x, y, z, w quaternions (B, 4) of the bodies."""
        return data.xpos[self.body_ids].copy(), xyzw(data.xquat[self.body_ids])
