"""Finding the object and the end-effector marker in a camera frame by colour."""

from __future__ import annotations

import cv2
import numpy as np

from dcoach.arm.calibration import ColourRange


def colour_mask(frame: np.ndarray, colour: ColourRange) -> np.ndarray:
    """Pixels of an RGB frame (H, W, 3) uint8 within the colour's HSV ranges: bool (H, W)."""
    hsv = cv2.cvtColor(frame, cv2.COLOR_RGB2HSV)
    mask = np.zeros(frame.shape[:2], dtype=np.uint8)
    for h0, s0, v0, h1, s1, v1 in colour.ranges:
        mask |= cv2.inRange(hsv, (h0, s0, v0), (h1, s1, v1))
    return mask.astype(bool)


def find_colour(frame: np.ndarray, colour: ColourRange) -> np.ndarray | None:
    """The centre (2,) [px, (u, v) as PinholeCamera] of the largest blob of `colour` in the
    frame, or None when fewer than colour.min_pixels match."""
    mask = colour_mask(frame, colour).astype(np.uint8)
    count, labels, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
    if count < 2:
        return None
    largest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    if stats[largest, cv2.CC_STAT_AREA] < colour.min_pixels:
        return None
    return centroids[largest] + 0.5  # pixel (r, c) covers [c, c + 1): its centre is c + 0.5
