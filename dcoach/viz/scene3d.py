"""The MuJoCo scene as rerun 3D primitives: one batch per geom type, posed each step."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import rerun as rr

# Geom groups MuJoCo shows by default; group 3 holds the collision geoms.
VISIBLE_GROUPS = (0, 1, 2)
SHAPES = {mujoco.mjtGeom.mjGEOM_BOX: "boxes", mujoco.mjtGeom.mjGEOM_CAPSULE: "capsules",
          mujoco.mjtGeom.mjGEOM_CYLINDER: "cylinders", mujoco.mjtGeom.mjGEOM_SPHERE: "spheres"}


def quaternions_xyzw(rotations: np.ndarray) -> np.ndarray:
    """Rotation matrices (N, 9) -> unit quaternions (N, 4) in rerun's x, y, z, w order."""
    out = np.empty((len(rotations), 4))
    wxyz = np.empty(4)
    for index, matrix in enumerate(rotations):
        mujoco.mju_mat2Quat(wxyz, matrix)
        out[index] = wxyz[[1, 2, 3, 0]]  # MuJoCo stores w, x, y, z
    return out


@dataclass
class GeomBatch:
    """The visible geoms of one type, either all fixed to the world or all moving."""

    shape: str
    ids: np.ndarray
    """Geom ids (K,)."""
    sizes: np.ndarray
    """MuJoCo sizes (K, 3) [m]."""
    colors: np.ndarray
    """RGBA (K, 4) in [0, 1]."""

    def archetype(self, positions: np.ndarray, rotations: np.ndarray):
        """The rerun archetype for these geoms at positions (K, 3) [m] and rotations (K, 9)."""
        quaternions = quaternions_xyzw(rotations)
        colors = (self.colors * 255).astype(np.uint8)
        if self.shape == "boxes":
            return rr.Boxes3D(centers=positions, half_sizes=self.sizes, quaternions=quaternions,
                              colors=colors, fill_mode="solid")
        if self.shape == "spheres":
            return rr.Ellipsoids3D(centers=positions, half_sizes=np.repeat(self.sizes[:, :1], 3, axis=1),
                                   colors=colors, fill_mode="solid")
        half = self.sizes[:, 1]
        if self.shape == "cylinders":
            return rr.Cylinders3D(centers=positions, lengths=2 * half, radii=self.sizes[:, 0],
                                  quaternions=quaternions, colors=colors, fill_mode="solid")
        # rerun's capsule starts at its translation and runs along its +z axis.
        axes = rotations.reshape(-1, 3, 3)[:, :, 2]
        return rr.Capsules3D(translations=positions - axes * half[:, None], lengths=2 * half,
                             radii=self.sizes[:, 0], quaternions=quaternions, colors=colors)


def geom_batches(model: mujoco.MjModel) -> tuple[list[GeomBatch], list[GeomBatch]]:
    """The visible geoms grouped by type: (fixed to the world, moving)."""
    fixed: list[GeomBatch] = []
    moving: list[GeomBatch] = []
    for geom_type, shape in SHAPES.items():
        ids = [g for g in range(model.ngeom)
               if model.geom_type[g] == geom_type and model.geom_group[g] in VISIBLE_GROUPS
               and model.geom_rgba[g, 3] > 0]
        for is_moving in (False, True):
            chosen = np.array([g for g in ids if (model.geom_bodyid[g] != 0) == is_moving], dtype=int)
            if len(chosen) == 0:
                continue
            colors = np.array([model.mat_rgba[model.geom_matid[g]] if model.geom_matid[g] >= 0
                               else model.geom_rgba[g] for g in chosen])
            batch = GeomBatch(shape=shape, ids=chosen, sizes=model.geom_size[chosen].copy(), colors=colors)
            (moving if is_moving else fixed).append(batch)
    return fixed, moving


def log_geoms(recording: rr.RecordingStream, prefix: str, batches: list[GeomBatch], data: mujoco.MjData,
              static: bool = False) -> None:
    """Log each batch at `prefix/<shape>` posed as in `data`."""
    for batch in batches:
        recording.log(f"{prefix}/{batch.shape}",
                      batch.archetype(data.geom_xpos[batch.ids], data.geom_xmat[batch.ids]), static=static)
