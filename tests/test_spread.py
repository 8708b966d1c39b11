"""The bootstrap intervals and spreads the claims and tables give: pure, seeded."""

import numpy as np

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
