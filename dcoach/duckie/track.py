"""The loop road and its curve gamma: tiles on a grid, and the centre line of the right lane through
them, from which a pose's signed distance d and heading term theta are computed exactly.

A map is a string of tile kinds driven in order from a start tile: 'S' straight, 'L' a left curve,
'R' a right curve (gym-duckietown's `straight`, `curve_left`, `curve_right`). Every tile is
`TILE_SIZE` square; the road fills a straight tile and, on a curve tile, the quarter disc of radius
one tile about the corner the road turns round. gamma is one segment a tile: a line on a straight,
a quarter circle on a curve, so that it is a closed G1 curve of lines and arcs (gym-duckietown
draws its curves as cubic Beziers through the same end points, close to these arcs), and the
closest point, d and theta have closed forms.

World frame: x east, y north, z up [m]; the start tile's south-west corner at the origin.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from dcoach.errors import ConfigError

TILE_SIZE = 0.585
"""Side of a road tile [m] (gym-duckietown's default `tile_size`)."""
LANE_OFFSET = 0.2 * TILE_SIZE
"""How far right of the road's centre the right lane's centre line runs [m]: gym-duckietown's
lane curves lie at 0.2 of a tile from the tile's centre line."""
ROAD_HALF_WIDTH = 0.5 * TILE_SIZE
"""Half the road's width [m]: the road fills its tile, white lines at the edges."""
LOOP_MAP = "SSSLSLLRRLSLSL"
"""The default loop, driven counter-clockwise from tile (1, 0) heading east: 6 straights, 6 left
and 2 right curves (an S-bend into a notch of the loop), 14 tiles on a 5 x 3 grid."""
HEADINGS = ((1, 0), (0, 1), (-1, 0), (0, -1))
"""Grid steps of the four headings: 0 east, 1 north, 2 west, 3 south (counter-clockwise)."""


@dataclass(frozen=True)
class LanePose:
    """Where a pose is relative to gamma."""

    d: float
    """Signed distance to gamma [m], positive left of it (gym-duckietown's `dist` sign: right is negative)."""
    theta: float
    """cos of the heading error to gamma's tangent: 1 along it, 0 across, -1 against (`dot_dir`)."""
    s: float
    """Arc length along gamma of the closest point [m], from the start of the first tile."""
    road_distance: float
    """How far the point lies outside the road surface [m] (0 on the road)."""


@dataclass(frozen=True)
class Segment:
    """One tile's piece of gamma: a line (curvature 0) or a quarter circle."""

    cell: tuple[int, int]
    """The tile's grid cell (column, row)."""
    kind: str
    """'S', 'L' or 'R'."""
    start: np.ndarray
    """(2,) where gamma enters the tile [m]."""
    heading: float
    """Heading of gamma where it enters the tile [rad], counter-clockwise from east."""
    s0: float
    """Arc length of gamma at the tile's entry [m]."""
    length: float
    """Arc length inside the tile [m]."""
    centre: np.ndarray | None
    """(2,) the corner the curve turns round (None on a straight)."""
    radius: float
    """The lane's radius about `centre` [m] (0 on a straight)."""

    @property
    def turn(self) -> int:
        """+1 left (counter-clockwise), -1 right, 0 straight."""
        return {"S": 0, "L": 1, "R": -1}[self.kind]


def tile_path(tiles: str, start_cell: tuple[int, int] = (1, 0), start_heading: int = 0
              ) -> list[tuple[tuple[int, int], int, str]]:
    """The cells (column, row), entry headings (HEADINGS index) and kinds of a map's tiles; a map
    that does not close on itself (back at its start, with its start heading) or crosses itself
    raises ConfigError."""
    if not tiles or set(tiles) - set("SLR"):
        raise ConfigError(f"a map is a string of S (straight), L (left curve) and R (right curve), got {tiles!r}")
    path, cell, heading = [], start_cell, start_heading
    for kind in tiles:
        path.append((cell, heading, kind))
        heading = (heading + {"S": 0, "L": 1, "R": -1}[kind]) % 4
        step = HEADINGS[heading]
        cell = (cell[0] + step[0], cell[1] + step[1])
    if cell != start_cell or heading != start_heading:
        raise ConfigError(f"map {tiles!r} does not close: it ends at cell {cell} heading {heading}, "
                          f"not at its start {start_cell} heading {start_heading}")
    cells = [c for c, _, _ in path]
    if len(set(cells)) != len(cells):
        raise ConfigError(f"map {tiles!r} visits a cell twice (no crossings)")
    return path


def wrap(angle: float) -> float:
    """An angle [rad] wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2 * math.pi) - math.pi


class LaneCurve:
    """gamma: the right lane's centre line through a map's tiles, and the road around it."""

    def __init__(self, tiles: str = LOOP_MAP, start_cell: tuple[int, int] = (1, 0), start_heading: int = 0):
        self.tiles = tiles
        self.segments: list[Segment] = []
        s = 0.0
        for cell, heading, kind in tile_path(tiles, start_cell, start_heading):
            angle = heading * math.pi / 2
            forward = np.array([math.cos(angle), math.sin(angle)])
            left = np.array([-forward[1], forward[0]])
            tile_centre = (np.array(cell, dtype=np.float64) + 0.5) * TILE_SIZE
            entry = tile_centre - 0.5 * TILE_SIZE * forward - LANE_OFFSET * left
            if kind == "S":
                segment = Segment(cell, kind, entry, angle, s, TILE_SIZE, None, 0.0)
            else:
                turn = 1 if kind == "L" else -1
                corner = tile_centre - 0.5 * TILE_SIZE * forward + turn * 0.5 * TILE_SIZE * left
                radius = 0.5 * TILE_SIZE + turn * LANE_OFFSET  # the right lane runs outside a left curve
                segment = Segment(cell, kind, entry, angle, s, radius * math.pi / 2, corner, radius)
            self.segments.append(segment)
            s += segment.length
        self.length = s
        """gamma's whole arc length [m]."""
        self.starts = [segment.s0 for segment in self.segments]
        self.cells = {segment.cell: index for index, segment in enumerate(self.segments)}

    # -- points along gamma -----------------------------------------------------------------------
    def segment_at(self, s: float) -> tuple[Segment, float]:
        """The segment holding arc length s [m] (wrapped round the loop) and s within it."""
        s = s % self.length
        index = max(0, bisect.bisect_right(self.starts, s) - 1)
        return self.segments[index], s - self.segments[index].s0

    def point(self, s: float) -> np.ndarray:
        """gamma's point (2,) [m] at arc length s."""
        return self.frame(s)[0]

    def frame(self, s: float) -> tuple[np.ndarray, float]:
        """gamma's point (2,) [m] and tangent heading [rad] at arc length s."""
        segment, local = self.segment_at(s)
        if segment.turn == 0:
            direction = np.array([math.cos(segment.heading), math.sin(segment.heading)])
            return segment.start + local * direction, segment.heading
        swept = segment.turn * local / segment.radius
        heading = segment.heading + swept
        # From the corner, the entry point lies at the heading's right (left curve) or left (right curve).
        radial = segment.heading - segment.turn * math.pi / 2 + swept
        point = segment.centre + segment.radius * np.array([math.cos(radial), math.sin(radial)])
        return point, heading

    def curvature(self, s: float) -> float:
        """gamma's signed curvature [1/m] at arc length s (positive turning left)."""
        segment, _ = self.segment_at(s)
        return 0.0 if segment.turn == 0 else segment.turn / segment.radius

    # -- a pose against gamma ---------------------------------------------------------------------
    def _against(self, segment: Segment, x: float, y: float) -> tuple[float, float, float, float]:
        """(d, tangent heading, local arc length, distance outside the tile's road) of the point
        (x, y) against one segment; the local arc length is clipped to the segment. Plain floats:
        this runs for every step of every episode."""
        if segment.turn == 0:
            cos, sin = math.cos(segment.heading), math.sin(segment.heading)
            rx, ry = x - segment.start[0], y - segment.start[1]
            along, lateral = cos * rx + sin * ry, -sin * rx + cos * ry
            outside_along = max(0.0, -along, along - segment.length)
            outside_across = max(0.0, abs(lateral - LANE_OFFSET) - ROAD_HALF_WIDTH)
            local = min(max(along, 0.0), segment.length)
            return lateral, segment.heading, local, math.hypot(outside_along, outside_across)
        rx, ry = x - segment.centre[0], y - segment.centre[1]
        rho = math.hypot(rx, ry)
        entry_radial = segment.heading - segment.turn * math.pi / 2
        # The angle swept from the entry in the direction of travel, wrapped about the tile's middle (pi/4).
        swept = segment.turn * wrap(math.atan2(ry, rx) - entry_radial - segment.turn * math.pi / 4) + math.pi / 4
        road_centre = 0.5 * TILE_SIZE
        if 0.0 <= swept <= math.pi / 2:
            outside = max(0.0, abs(rho - road_centre) - ROAD_HALF_WIDTH)
        else:  # beyond an end of the tile: the distance to that end's edge
            swept = 0.0 if swept < 0 else math.pi / 2
            radial = entry_radial + segment.turn * swept
            along = math.cos(radial) * rx + math.sin(radial) * ry
            across = abs(-math.sin(radial) * rx + math.cos(radial) * ry)
            outside = math.hypot(across, max(0.0, abs(along - road_centre) - ROAD_HALF_WIDTH))
        d = segment.turn * (segment.radius - rho)
        return d, segment.heading + segment.turn * swept, swept * segment.radius, outside

    def lane_pose(self, x: float, y: float, yaw: float) -> LanePose:
        """d, theta and the closest arc length of the pose (x, y [m], yaw [rad] from east).

        The segment is the one whose road holds the point (the tile it stands on), else the one
        whose road is nearest; on a tile boundary, the one whose lane is nearer."""
        x, y = float(x), float(y)
        cell = (math.floor(x / TILE_SIZE), math.floor(y / TILE_SIZE))
        index = self.cells.get(cell)
        if index is not None:
            against = self._against(self.segments[index], x, y)
            if against[3] == 0.0:  # on its own tile's road: no other segment's road holds it
                return self._pose(self.segments[index], against, yaw)
        best = None
        for segment in self.segments:
            against = self._against(segment, x, y)
            key = (against[3], abs(against[0]))
            if best is None or key < best[0]:
                best = (key, segment, against)
        return self._pose(best[1], best[2], yaw)

    @staticmethod
    def _pose(segment: Segment, against: tuple[float, float, float, float], yaw: float) -> LanePose:
        d, heading, local, outside = against
        return LanePose(d=d, theta=math.cos(yaw - heading), s=segment.s0 + local, road_distance=outside)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The grid's lower-left and upper-right corners (2,) [m] (the tiles' bounding box)."""
        cells = np.array(list(self.cells), dtype=np.float64)
        return cells.min(axis=0) * TILE_SIZE, (cells.max(axis=0) + 1) * TILE_SIZE


__all__ = ["HEADINGS", "LANE_OFFSET", "LOOP_MAP", "LaneCurve", "LanePose", "ROAD_HALF_WIDTH", "Segment", "TILE_SIZE",
           "tile_path", "wrap"]
