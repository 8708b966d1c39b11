"""The bootstrap intervals and spreads the claims and tables give: pure, seeded."""

import numpy as np
import pytest

from dcoach.evaluation.spread import Spread, bootstrap_interval, difference_interval
from dcoach.scoring import RETURN


def test_the_bootstrap_interval_covers_the_mean_and_is_the_same_for_a_seed():
    values = [0.02, 0.03, 0.025, 0.04, 0.018, 0.022, 0.035]
    low, high = bootstrap_interval(values)
    assert low < np.mean(values) < high and high - low < max(values) - min(values)
    assert bootstrap_interval(values) == (low, high) and bootstrap_interval(values, seed=1) != (low, high)
    assert bootstrap_interval([3.0]) == (3.0, 3.0)
    low, high = bootstrap_interval([1.0, 2.0, float("inf")], np.median)  # a level never reached: no NaN
    assert low == 1.0 and high == float("inf")
    far, near = difference_interval([5.0, 5.1, 4.9], [1.0, 1.1, 0.9]), difference_interval([1.0, 1.2], [1.1, 0.9])
    assert far[0] > 3.5 and near[0] < 0 < near[1]
    spread = Spread.of([1.0, None, 3.0])
    assert spread.n == 2 and spread.mean == spread.median == 2.0 and Spread.of([None]) is None
    assert spread.shown(RETURN).median == -2.0 and spread.shown(RETURN).low == -spread.high


def test_the_bootstrap_interval_is_the_resampled_statistic_s_percentiles():
    # Of the 27 equally likely resamples of (1, 2, 4), one has mean 1 (3.7%) and three mean 4/3
    # (11.1% more), one mean 4 and three 10/3: the 95% interval reaches 1 and 4, the 90% one does not.
    values = np.array([1.0, 2.0, 4.0])
    assert bootstrap_interval(values, np.mean) == pytest.approx((1.0, 4.0))
    assert bootstrap_interval(values, np.mean, confidence=0.9) == pytest.approx((4 / 3, 10 / 3))
    assert bootstrap_interval(np.array([0.5]), np.median) == (0.5, 0.5)
    with pytest.raises(ValueError, match="at least one value"):
        bootstrap_interval(np.array([]), np.mean)
