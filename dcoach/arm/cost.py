"""The paper's cost: the end effector's distance to the object in the overhead image."""

from __future__ import annotations

import math

import numpy as np


def image_distance_cost(ee_px: np.ndarray, object_px: np.ndarray, width: int, height: int) -> float:
    """Euclidean pixel distance between two points (2,) divided by the image diagonal: in [0, 1]
    for points inside a width x height image."""
    distance = float(np.hypot(*(np.asarray(ee_px, dtype=np.float64) - np.asarray(object_px, dtype=np.float64))))
    return distance / math.hypot(width, height)
