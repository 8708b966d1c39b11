"""Resizing camera frames for the policy, the same way in simulation and on the real arm."""

from __future__ import annotations

from functools import lru_cache

import numpy as np


@lru_cache(maxsize=32)
def _area_weights(source: int, target: int) -> np.ndarray:
    """(target, source) matrix averaging the source samples that each target sample covers."""
    weights = np.zeros((target, source), dtype=np.float32)
    scale = source / target
    for index in range(target):
        start, stop = index * scale, (index + 1) * scale
        for s in range(int(np.floor(start)), int(np.ceil(stop))):
            overlap = min(stop, s + 1) - max(start, s)
            if overlap > 0:
                weights[index, s] = overlap / scale
    return weights


def resize_area(image: np.ndarray, height: int, width: int) -> np.ndarray:
    """Area-average resize of a uint8 image (H, W, C) to (height, width, C), uint8.

    Each output pixel is the mean of the input area it covers (as OpenCV's INTER_AREA), so a frame
    of any aspect ratio is mapped whole onto the output.
    """
    if image.shape[0] == height and image.shape[1] == width:
        return image
    if image.shape[0] == 2 * height and image.shape[1] == 2 * width:
        # The common case of a 2x supersampled render: four additions instead of a product.
        total = (image[0::2, 0::2].astype(np.uint16) + image[1::2, 0::2]
                 + image[0::2, 1::2] + image[1::2, 1::2])
        return ((total + 2) >> 2).astype(np.uint8)
    rows = _area_weights(image.shape[0], height)   # (height, H)
    cols = _area_weights(image.shape[1], width)    # (width, W)
    resized = np.einsum("hH,HWc,wW->hwc", rows, image.astype(np.float32), cols, optimize=True)
    return np.clip(resized + 0.5, 0, 255).astype(np.uint8)
