"""The metrics a task can be scored by, one frozen record each: its name, which way is better, its
unit, its reference levels, how its per-step file makes a curve, and the levels of the teacher's
figure whose teacher time to reach is reported.

Everything that compares figures works on *losses*: the metric's values oriented so that lower is
better (a cost as it is, a return negated). `Metric.loss` turns a figure into one, once, where a
curve or a summary's figures are read; `Metric.shown` turns it back for a table or a plot.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from dcoach.errors import ConfigError


@dataclass(frozen=True)
class Metric:
    """How a task's figure is read and compared."""

    name: str
    """'cost' or 'return': summary.json's key ('final_cost', 'final_return') and the tables' word."""
    higher_is_better: bool
    """A return improves upwards, a cost downwards."""
    unit: str
    """What a value is, in words for an axis ('cost (image distance / diagonal)')."""
    home_label: str
    """The home level's name: the home pose held (the arm), the home action held (the car)."""
    per_episode: bool
    """How the curve is read: False, the per-step figure averaged over each second of costs.csv;
    True, the return of the last episode ended by each second of rewards.csv."""
    steps_file: str
    """The session's per-step file the curve is read from."""
    effort_factors: tuple[float, ...]
    """Factors of the teacher's figure whose teacher time to reach the evaluation reports: multiples of
    the teacher's cost, or fractions of the teacher's return."""
    digits: int
    """Decimals a table gives a value with."""
    log_scale: bool
    """Whether a plot of its curves takes a log axis (costs span decades; returns go negative)."""
    floor: str | None
    """The level its unlearning ratio measures the excess over: None, zero (a cost's best); 'teacher',
    the teacher's level (a return has no natural best)."""

    def loss(self, value: float | None) -> float | None:
        """A figure as a loss (lower is better); None stays None."""
        return None if value is None else (-value if self.higher_is_better else value)

    def losses(self, values: np.ndarray) -> np.ndarray:
        """A curve's values as losses (lower is better): a copy, as float."""
        array = np.asarray(values, dtype=float)
        return -array if self.higher_is_better else array.copy()

    def shown(self, loss: float | None) -> float | None:
        """A loss back in the metric's own values (its own inverse: the negation is its own)."""
        return self.loss(loss)

    def shown_curve(self, losses: np.ndarray) -> np.ndarray:
        """A curve of losses back in the metric's own values."""
        return self.losses(losses)

    def effort_level(self, factor: float, teacher: float) -> float:
        """The figure `factor` of the teacher's `teacher`: factor x its cost, or factor x its return
        (both in the metric's own values)."""
        return factor * teacher

    def effort_key(self, factor: float) -> str:
        """summary.json's key of an effort level ('2x_teacher')."""
        return f"{factor:g}x_teacher"

    def format(self, value: float | None) -> str:
        """A value for a table: '-' if unknown."""
        return "-" if value is None else f"{value:.{self.digits}f}"


COST = Metric(name="cost", higher_is_better=False, unit="cost (image distance / diagonal)", home_label="home pose",
              per_episode=False, steps_file="costs.csv", effort_factors=(3.0, 2.0, 1.5), digits=4, log_scale=True,
              floor=None)
RETURN = Metric(name="return", higher_is_better=True, unit="episode return (of the last episode ended)",
                home_label="home action", per_episode=True, steps_file="rewards.csv",
                effort_factors=(0.5, 0.8, 0.95), digits=1, log_scale=False, floor="teacher")

METRICS: Mapping[str, Metric] = MappingProxyType({metric.name: metric for metric in (COST, RETURN)})
"""Every metric, by name."""


def metric_named(name: str) -> Metric:
    """The metric `name` ('cost' or 'return'); another name raises ConfigError naming those there are."""
    try:
        return METRICS[name]
    except KeyError:
        raise ConfigError(f"unknown metric {name!r}; allowed: {', '.join(METRICS)}") from None


__all__ = ["COST", "METRICS", "Metric", "RETURN", "metric_named"]
