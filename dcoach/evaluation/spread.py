"""A figure over sessions: its mean and median, each with a 95% bootstrap interval (seeded, so the
same sessions give the same interval), and the central 60% of the sessions."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from dcoach.scoring import Metric

CONFIDENCE = 0.95
"""The bootstrap intervals' coverage."""
RESAMPLES = 2000
"""Bootstrap resamples an interval is drawn from."""
SEED = 0
"""The bootstrap's seed: an interval is a function of the sessions alone."""


Statistic = Callable[..., np.ndarray]
"""A statistic over an axis: np.mean, np.median (called as statistic(draws, axis=1))."""


def resampled(values: Sequence[float], statistic: Statistic, resamples: int, rng: np.random.Generator) -> np.ndarray:
    """`statistic` of `resamples` resamples of `values` (n,) with replacement: (resamples,)."""
    array = np.asarray(values, dtype=float)
    if array.size == 0:
        raise ValueError("a bootstrap interval needs at least one value in each group")
    return statistic(array[rng.integers(0, array.size, size=(resamples, array.size))], axis=1)


def quantile_interval(draws: np.ndarray, confidence: float) -> tuple[float, float]:
    """The interval between the (1 - confidence) / 2 and (1 + confidence) / 2 quantiles of `draws`,
    taken on the draws themselves (no interpolation, so infinite draws give infinite bounds, not NaN)."""
    tail = (1.0 - confidence) / 2.0
    with np.errstate(invalid="ignore"):  # inf - inf among the draws of a difference
        low, high = np.quantile(draws, [tail, 1.0 - tail], method="inverted_cdf")
    return float(low), float(high)


def bootstrap_interval(values: Sequence[float], statistic: Statistic = np.mean, confidence: float = CONFIDENCE,
                       resamples: int = RESAMPLES, seed: int = SEED) -> tuple[float, float]:
    """The percentile bootstrap interval of `statistic` over `values` (n,): `resamples` resamples of n
    with replacement from numpy's Generator seeded with `seed`, their quantiles (`quantile_interval`).
    A level never reached (inf) gives an infinite bound; one value gives (value, value)."""
    return quantile_interval(resampled(values, statistic, resamples, np.random.default_rng(seed)), confidence)


def difference_interval(first: Sequence[float], second: Sequence[float], statistic: Statistic = np.mean,
                        confidence: float = CONFIDENCE, resamples: int = RESAMPLES,
                        seed: int = SEED) -> tuple[float, float]:
    """The bootstrap interval of statistic(first) - statistic(second), the two groups (two variants'
    sessions) resampled independently from one Generator seeded with `seed`."""
    rng = np.random.default_rng(seed)
    return quantile_interval(resampled(first, statistic, resamples, rng) - resampled(second, statistic, resamples, rng),
                             confidence)


@dataclass(frozen=True)
class Spread:
    """A figure over n sessions: mean and median with their 95% bootstrap intervals, and the 20th and
    80th percentiles (the central 60%, as the evaluation's tables give it)."""

    n: int
    mean: float
    mean_interval: tuple[float, float]
    median: float
    median_interval: tuple[float, float]
    low: float
    """20th percentile."""
    high: float
    """80th percentile."""

    @classmethod
    def of(cls, values: Sequence[float | None]) -> "Spread | None":
        """The spread of the known values (None are left out); None if none is known."""
        kept = np.asarray([v for v in values if v is not None], dtype=float)
        if kept.size == 0:
            return None
        with np.errstate(invalid="ignore"):  # inf - inf in a percentile's interpolation is NaN: see figure()
            low, high = np.percentile(kept, 20), np.percentile(kept, 80)
        return cls(n=int(kept.size), mean=float(np.mean(kept)), mean_interval=bootstrap_interval(kept),
                   median=float(np.median(kept)), median_interval=bootstrap_interval(kept, np.median),
                   low=float(low), high=float(high))

    def shown(self, metric: Metric) -> "Spread":
        """The spread of losses back in `metric`'s own values (a return's negation turns the order)."""
        if not metric.higher_is_better:
            return self

        def flip(interval: tuple[float, float]) -> tuple[float, float]:
            return -interval[1], -interval[0]
        return Spread(self.n, -self.mean, flip(self.mean_interval), -self.median, flip(self.median_interval),
                      -self.high, -self.low)

    def central(self) -> dict[str, float | None]:
        """summary.json's form: {"median", "low", "high"} (an infinite figure, never reached, is None)."""
        return {"median": figure(self.median), "low": figure(self.low), "high": figure(self.high)}


def figure(value: float) -> float | None:
    """A finite number, or None for an infinite or undefined one (a level never reached)."""
    return float(value) if math.isfinite(value) else None


def describe(spread: Spread | None, digits: int, unit: str = "") -> str:
    """'mean 0.021 [0.018, 0.025], median 0.020 [0.017, 0.026] (n=7)': a spread in words for a report;
    an infinite bound reads 'never'. '-' for None."""
    if spread is None:
        return "-"

    def number(value: float) -> str:
        return "never" if math.isinf(value) else f"{value:.{digits}f}{unit}"

    def interval(pair: tuple[float, float]) -> str:
        return f"[{number(pair[0])}, {number(pair[1])}]"
    return (f"mean {number(spread.mean)} {interval(spread.mean_interval)}, median {number(spread.median)} "
            f"{interval(spread.median_interval)} (n={spread.n})")


__all__ = ["CONFIDENCE", "RESAMPLES", "SEED", "Spread", "bootstrap_interval", "describe", "difference_interval",
           "figure"]
