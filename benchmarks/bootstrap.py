"""A seeded percentile bootstrap: how far a statistic of a few sessions could move with other sessions."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

LEVEL = 0.95
"""The interval's coverage the docs' tables give."""


def bootstrap_interval(values: np.ndarray, statistic: Callable[..., np.ndarray], rng_seed: int = 0,
                       draws: int = 2000, level: float = LEVEL) -> tuple[float, float]:
    """The `level` percentile bootstrap interval of `statistic` (a numpy reduction taking `axis`, such
    as np.median or np.mean) over `values` (shape (n,), n >= 1), from `draws` resamples of n values
    drawn with replacement; seeded, so the same data give the same interval. One value gives that value."""
    values = np.asarray(values, dtype=float)
    if values.ndim != 1 or len(values) == 0:
        raise ValueError(f"bootstrap_interval needs a non-empty 1-D array of values, got shape {values.shape}")
    if not 0 < level < 1:
        raise ValueError(f"level is a coverage in (0, 1), got {level}")
    rng = np.random.default_rng(rng_seed)
    samples = rng.choice(values, size=(draws, len(values)), replace=True)
    estimates = statistic(samples, axis=1)
    tail = (1 - level) / 2 * 100
    return float(np.percentile(estimates, tail)), float(np.percentile(estimates, 100 - tail))
