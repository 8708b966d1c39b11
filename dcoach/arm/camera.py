"""The overhead camera as a pinhole model: exact projection of world points to pixels."""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from dcoach.errors import ConfigError


@dataclass(frozen=True)
class PinholeCamera:
    """A MuJoCo camera at a given image size.

    Pixel coordinates (u, v): u to the right, v down, origin at the top-left corner of the image,
    so the centre of pixel (row r, column c) is (c + 0.5, r + 0.5).
    """

    position: np.ndarray
    """(3,) optical centre in the world frame [m]."""
    rotation: np.ndarray
    """(3, 3) camera axes in the world frame as columns: x right, y up, looking along -z."""
    focal_px: tuple[float, float]
    """(fx, fy) focal lengths in pixels of this image size."""
    width: int
    """Image width [px]."""
    height: int
    """Image height [px]."""

    @classmethod
    def from_model(cls, model: mujoco.MjModel, data: mujoco.MjData, name: str,
                   width: int, height: int) -> "PinholeCamera":
        """The camera `name` as posed in `data` (after mj_forward), for a width x height image.

        A camera given by its intrinsics (sensorsize, focal) keeps its field at every image size,
        as MuJoCo renders it; one given by fovy has square pixels and a width set by the aspect.
        """
        camera_id = model.camera(name).id
        sensor = model.cam_sensorsize[camera_id]
        if sensor[0] > 0 and sensor[1] > 0:
            fx, fy, px, py = model.cam_intrinsic[camera_id]
            if px != 0 or py != 0:
                raise ConfigError(f"camera {name!r} has a principal point offset; only 0 0 is supported")
            focal = (fx / sensor[0] * width, fy / sensor[1] * height)
        else:
            f = 0.5 * height / math.tan(math.radians(model.cam_fovy[camera_id]) / 2.0)
            focal = (f, f)
        camera = data.camera(name)
        return cls(position=camera.xpos.copy(), rotation=camera.xmat.reshape(3, 3).copy(),
                   focal_px=(float(focal[0]), float(focal[1])), width=width, height=height)

    def project(self, points: np.ndarray) -> np.ndarray:
        """World points (..., 3) [m] -> pixel coordinates (..., 2) [px]."""
        points = np.asarray(points, dtype=np.float64)
        local = (points - self.position) @ self.rotation  # (..., 3) in camera axes
        depth = -local[..., 2]
        u = 0.5 * self.width + self.focal_px[0] * local[..., 0] / depth
        v = 0.5 * self.height - self.focal_px[1] * local[..., 1] / depth
        return np.stack([u, v], axis=-1)

    def unproject(self, pixels: np.ndarray, height: float) -> np.ndarray:
        """Pixel coordinates (..., 2) [px] -> the world points (..., 3) [m] they show on the
        horizontal plane z = height (the inverse of `project` for points on that plane)."""
        pixels = np.asarray(pixels, dtype=np.float64)
        x = (pixels[..., 0] - 0.5 * self.width) / self.focal_px[0]
        y = -(pixels[..., 1] - 0.5 * self.height) / self.focal_px[1]
        rays = np.stack([x, y, -np.ones_like(x)], axis=-1) @ self.rotation.T  # (..., 3) world directions
        scale = (height - self.position[2]) / rays[..., 2]
        return self.position + rays * scale[..., None]
