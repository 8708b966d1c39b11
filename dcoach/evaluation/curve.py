"""A session's curve as the claims read it: its figure against teacher minutes, as losses (lower is
better: a return negated once, here), either the curve recorded while teaching (costs.csv /
rewards.csv, a value a second) or the held-out curve (the policy scored alone at fixed minutes,
summary.json's `held_out_curve`)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dcoach.errors import SessionError
from dcoach.scoring import Metric

TAUGHT = "taught"
"""The curve recorded while the teacher corrects (its corrections flatter the policy)."""
HELD_OUT = "held-out"
"""The policy scored alone, without the teacher, at fixed points of teacher time."""

SMOOTHING_SECONDS = 30
"""A taught curve is read as a running mean over this many simulated seconds (one second is noise)."""


def trailing_mean(values: np.ndarray, window: int) -> np.ndarray:
    """Mean of the last `window` values at each index (fewer at the start), same length."""
    sums = np.cumsum(np.insert(np.asarray(values, dtype=float), 0, 0.0))
    counts = np.minimum(np.arange(1, len(values) + 1), window)
    return (sums[1:] - sums[np.arange(len(values)) + 1 - counts]) / counts


@dataclass(frozen=True, eq=False)
class Curve:
    """A figure against teacher time, as losses."""

    kind: str
    """TAUGHT or HELD_OUT."""
    minutes: np.ndarray
    """(n,) teacher time of each point [simulated min], increasing."""
    losses: np.ndarray
    """(n,) the figure there as a loss (a cost; a return negated)."""

    @property
    def smooth(self) -> np.ndarray:
        """(n,) the curve as levels are read from it: a taught curve's running mean over
        SMOOTHING_SECONDS (the first full window on; before it, a shorter mean), a held-out
        curve's points as they are (each a mean over its episodes already)."""
        return trailing_mean(self.losses, SMOOTHING_SECONDS) if self.kind == TAUGHT else self.losses

    @property
    def end(self) -> float:
        """The last point's minute (0 for an empty curve)."""
        return float(self.minutes[-1]) if len(self.minutes) else 0.0

    def level_between(self, start: float, end: float) -> float | None:
        """Mean loss over the points in (start, end] [min]; a held-out curve with no point there reads
        its line at the middle of the span, if the curve spans it; None otherwise."""
        inside = (self.minutes > start) & (self.minutes <= end)
        if inside.any():
            return float(np.mean(self.losses[inside]))
        middle = (start + end) / 2.0
        if self.kind == HELD_OUT and len(self.minutes) and self.minutes[0] <= middle <= self.minutes[-1]:
            return float(np.interp(middle, self.minutes, self.losses))
        return None

    def minutes_to(self, level: float) -> float | None:
        """The first minute at which the curve (`smooth`; for a taught curve from its first full
        window on) is at or below the loss `level`; None if it never is."""
        if not len(self.losses):
            return None
        first = min(SMOOTHING_SECONDS, len(self.losses)) - 1 if self.kind == TAUGHT else 0
        reached = np.flatnonzero(self.smooth[first:] <= level)
        return float(self.minutes[first + reached[0]]) if len(reached) else None

    def worst_dip_after(self, minute: float) -> float | None:
        """The largest rise of the curve (`smooth`) above its running best from `minute` on, in
        loss units (0 for a curve that never gets worse; None if no point lies at or after it)."""
        after = self.minutes >= minute
        if not after.any():
            return None
        values = self.smooth[after]
        return float(np.max(values - np.minimum.accumulate(values)))


def taught_curve(seconds: np.ndarray, values: np.ndarray, metric: Metric) -> Curve:
    """The taught curve from a session's per-second curve (`metrics.session_curve`: second s (n,),
    the metric's value there (n,)), its values turned into losses."""
    return Curve(TAUGHT, np.asarray(seconds, dtype=float) / 60.0, metric.losses(values))


def held_out_curve(points: Sequence[dict], metric: Metric, where: str | Path = "summary.json") -> Curve | None:
    """The held-out curve from summary.json's `held_out_curve` (a point a dict: "minute", "episodes",
    "cost" or "return", "success_rate"); a point whose figure is null (no episode scored) is left out.
    None for no points. A point without a minute or the metric's figure raises SessionError naming
    `where`."""
    minutes, values = [], []
    for index, point in enumerate(points):
        if not isinstance(point, dict) or "minute" not in point or metric.name not in point:
            raise SessionError(f"{where}: held_out_curve point {index} is {point!r}; each point needs a 'minute' "
                               f"and a {metric.name!r} (null where no episode was scored)")
        if point[metric.name] is not None:
            minutes.append(float(point["minute"]))
            values.append(float(point[metric.name]))
    if not minutes:
        return None
    order = np.argsort(minutes, kind="stable")
    return Curve(HELD_OUT, np.asarray(minutes)[order], metric.losses(np.asarray(values)[order]))


def final_success_rate(points: Sequence[dict]) -> float | None:
    """The success rate of a held-out curve's last point (the final policy); None without points or
    where the task has no success (null)."""
    if not points:
        return None
    last = max(points, key=lambda point: float(point.get("minute", 0.0)))
    rate = last.get("success_rate")
    return None if rate is None else float(rate)


__all__ = ["Curve", "HELD_OUT", "SMOOTHING_SECONDS", "TAUGHT", "final_success_rate", "held_out_curve", "taught_curve",
           "trailing_mean"]
