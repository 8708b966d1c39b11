"""The road's picture: a map's tiles painted into an RGB image, the floor texture of the scene.

Dark road, white outer lines, a yellow dashed centre line, grass around (gym-duckietown's look,
in flat colours chosen so that the grey image keeps them apart).
"""

from __future__ import annotations

import numpy as np

from dcoach.duckie.track import HEADINGS, TILE_SIZE, LaneCurve

PIXELS_PER_METRE = 200
"""Texture resolution [px/m]: 5 mm a pixel, the yellow line 5 px wide."""
MARGIN_TILES = 1
"""Grass painted around the grid [tiles]; beyond it lies the grass plane."""
WHITE_LINE_WIDTH = 0.048
"""The outer white lines' width [m] (Duckietown's 5 cm tape, 4.8 cm in its specification)."""
YELLOW_LINE_WIDTH = 0.024
"""The centre line's width [m]."""
DASHES_PER_TILE = 5
"""Yellow dashes along a tile; each is half its period long."""
ROAD = (38, 38, 42)
WHITE = (235, 235, 235)
YELLOW = (240, 190, 20)
GRASS = (70, 140, 60)
"""Colours (RGB uint8). In grey (ITU-R 601): road 38, white 235, yellow 186, grass 110."""


def texture_extent(curve: LaneCurve) -> tuple[np.ndarray, np.ndarray]:
    """The painted area's lower-left and upper-right corners (2,) [m]: the grid and its margin."""
    low, high = curve.bounds()
    return low - MARGIN_TILES * TILE_SIZE, high + MARGIN_TILES * TILE_SIZE


def paint_road(curve: LaneCurve) -> np.ndarray:
    """The floor texture, uint8 (H, W, 3), row 0 at the north edge, column 0 at the west edge."""
    low, high = texture_extent(curve)
    width, height = np.round((high - low) * PIXELS_PER_METRE).astype(int)
    xs = low[0] + (np.arange(width) + 0.5) / PIXELS_PER_METRE
    ys = high[1] - (np.arange(height) + 0.5) / PIXELS_PER_METRE
    image = np.empty((height, width, 3), dtype=np.uint8)
    image[:] = GRASS
    half = 0.5 * TILE_SIZE
    for segment in curve.segments:
        heading = HEADINGS[round(segment.heading / (np.pi / 2)) % 4]
        forward, left = np.array(heading, dtype=np.float64), np.array([-heading[1], heading[0]], dtype=np.float64)
        centre = (np.array(segment.cell, dtype=np.float64) + 0.5) * TILE_SIZE
        # Only the pixels of the tile's square are computed: a map's worth of each is 35x the work.
        columns = np.flatnonzero(np.abs(xs - centre[0]) <= half)
        rows = np.flatnonzero(np.abs(ys - centre[1]) <= half)
        window = (slice(rows[0], rows[-1] + 1), slice(columns[0], columns[-1] + 1))
        x, y = np.meshgrid(xs[window[1]], ys[window[0]])
        dx, dy = x - centre[0], y - centre[1]
        if segment.turn == 0:
            across = dx * left[0] + dy * left[1]           # from the road's centre line, left positive
            along = dx * forward[0] + dy * forward[1] + half
            road = np.ones(x.shape, dtype=bool)
        else:
            rx, ry = x - segment.centre[0], y - segment.centre[1]
            rho = np.hypot(rx, ry)
            across = segment.turn * (half - rho)
            entry = segment.heading - segment.turn * np.pi / 2
            swept = segment.turn * (np.arctan2(ry, rx) - entry)
            along = np.mod(swept, 2 * np.pi) * half
            road = rho <= TILE_SIZE
        edge = np.abs(across)
        tile = image[window]
        tile[road] = ROAD
        tile[road & (edge >= half - WHITE_LINE_WIDTH)] = WHITE
        tile[road & (edge <= YELLOW_LINE_WIDTH / 2)
             & (np.mod(along, TILE_SIZE / DASHES_PER_TILE) < TILE_SIZE / DASHES_PER_TILE / 2)] = YELLOW
    return image


__all__ = ["GRASS", "PIXELS_PER_METRE", "ROAD", "WHITE", "YELLOW", "paint_road", "texture_extent"]
