"""The metric records: each task's, and a return negated once and back."""

import numpy as np
import pytest

from dcoach.errors import ConfigError
from dcoach.scoring import COST, RETURN, metric_named


def test_each_task_names_its_metric_record():
    from dcoach.registry import task_spec
    assert task_spec("car_racing").measure is RETURN and task_spec("car_racing").higher_is_better
    assert task_spec("reacher").measure is COST and not task_spec("pusher").higher_is_better
    assert RETURN.steps_file == "rewards.csv" and RETURN.per_episode and COST.steps_file == "costs.csv"
    with pytest.raises(ConfigError, match="unknown metric 'speed'; allowed: cost, return"):
        metric_named("speed")


def test_a_return_becomes_a_loss_and_back_and_a_cost_is_its_own_loss():
    values = np.array([-50.0, 800.0])
    assert RETURN.losses(values).tolist() == [50.0, -800.0]
    assert RETURN.shown_curve(RETURN.losses(values)).tolist() == values.tolist()
    assert COST.losses(values).tolist() == values.tolist() and COST.loss(None) is None
    assert RETURN.format(812.345) == "812.3" and COST.format(0.01234) == "0.0123" and COST.format(None) == "-"
