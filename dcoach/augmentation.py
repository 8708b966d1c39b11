"""Random-shift augmentation of training images (DrQ: Kostrikov, Yarats and Fergus 2020).

Each image of a batch is padded by repeating its border pixels `pad` times on every side, then
cropped back to its own size at a random offset: its content moves by up to `pad` pixels along
each axis, a different shift for every image. DrQ-v2 (Yarats et al. 2021) does the same with a
bilinear `grid_sample` whose shifts are whole pixels, which is this crop written for a GPU; on
uint8 images on a CPU the crop is exact and cheaper (no float copy, no interpolation).
"""

from __future__ import annotations

import numpy as np

from dcoach.errors import ConfigError


def random_shift(images: np.ndarray, pad: int, rng: np.random.Generator) -> np.ndarray:
    """Images (B, H, W, C) each shifted by its own whole number of pixels in [-pad, pad] along
    each axis, the border repeated into the space uncovered; same shape and dtype. pad 0 returns
    `images` itself and draws nothing from `rng`."""
    if pad < 0:
        raise ConfigError(f"a random shift pads by a number of pixels >= 0 (0: none), got {pad}")
    if pad == 0:
        return images
    if images.ndim != 4:
        raise ConfigError(f"random shift applies to images (B, H, W, C), got an array of shape {images.shape}")
    count, height, width = images.shape[:3]
    padded = np.pad(images, ((0, 0), (pad, pad), (pad, pad), (0, 0)), mode="edge")
    offsets = rng.integers(0, 2 * pad + 1, size=(count, 2))
    shifted = np.empty_like(images)
    for index, (row, col) in enumerate(offsets):
        shifted[index] = padded[index, row:row + height, col:col + width]
    return shifted
