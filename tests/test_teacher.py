import math

import numpy as np
import pytest

from dcoach import ConfigError, SimulatedTeacher, TeacherConfig


def test_sign_of_the_difference_per_dimension():
    teacher = SimulatedTeacher(TeacherConfig(alpha=1.0, tau=0.0), np.random.default_rng(0))
    h = teacher.feedback(np.array([0.2, -0.5, 0.0]), np.array([0.5, -0.9, 0.0]), step=0)
    assert h.tolist() == [1, -1, 0]


def test_feedback_probability_decays_as_alpha_exp_minus_tau_t():
    config = TeacherConfig(alpha=0.6, tau=1e-3)
    teacher = SimulatedTeacher(config, np.random.default_rng(1))
    assert teacher.feedback_probability(0) == pytest.approx(0.6)
    assert teacher.feedback_probability(1000) == pytest.approx(0.6 * math.exp(-1.0))
    for step, expected in [(0, 0.6), (1000, 0.6 * math.exp(-1.0))]:
        given = [np.any(teacher.feedback(np.zeros(2), np.ones(2), step)) for _ in range(4000)]
        assert np.mean(given) == pytest.approx(expected, abs=0.03)


def test_dead_zone_and_flips():
    quiet = SimulatedTeacher(TeacherConfig(alpha=1.0, tau=0.0, dead_zone=0.1), np.random.default_rng(0))
    assert quiet.feedback(np.array([0.0, 0.0]), np.array([0.05, 0.5]), 0).tolist() == [0, 1]
    wrong = SimulatedTeacher(TeacherConfig(alpha=1.0, tau=0.0, flip_probability=1.0), np.random.default_rng(0))
    assert wrong.feedback(np.array([0.0, 0.0]), np.array([0.5, -0.5]), 0).tolist() == [-1, 1]


@pytest.mark.parametrize("values", [{"alpha": 1.5}, {"tau": -1.0}, {"dead_zone": -0.1}, {"flip_probability": 2.0}])
def test_out_of_range_settings_are_refused(values):
    with pytest.raises(ConfigError):
        TeacherConfig(**values)
