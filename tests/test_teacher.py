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


def moving_trajectory(steps: int = 40) -> list[tuple[np.ndarray, np.ndarray]]:
    """(agent action, oracle action) per step: the oracle moves right then left, the agent stays at 0."""
    oracle = np.concatenate([np.linspace(-1, 1, steps // 2), np.linspace(1, -1, steps // 2)])
    return [(np.zeros(2), np.array([x, -x])) for x in oracle]


def test_a_delay_gives_the_correction_for_what_the_teacher_saw_that_long_before():
    trajectory = moving_trajectory()
    delayed = SimulatedTeacher(TeacherConfig(alpha=1.0, tau=0.0, delay=0.3), np.random.default_rng(0), period=0.1)
    at_once = SimulatedTeacher(TeacherConfig(alpha=1.0, tau=0.0), np.random.default_rng(0), period=0.1)
    given = [delayed.feedback(agent, oracle, step) for step, (agent, oracle) in enumerate(trajectory)]
    prompt = [at_once.feedback(agent, oracle, step) for step, (agent, oracle) in enumerate(trajectory)]
    assert all(not np.any(h) for h in given[:3])  # nothing seen 0.3 s ago yet
    for step in range(3, len(trajectory)):
        assert given[step].tolist() == prompt[step - 3].tolist(), step


def test_a_spread_delay_is_drawn_per_correction_around_the_median():
    teacher = SimulatedTeacher(TeacherConfig(alpha=1.0, tau=0.0, delay=0.4, delay_spread=0.3),
                               np.random.default_rng(0), period=0.01)
    delays = [teacher._delay_steps() * 0.01 for _ in range(4000)]
    assert np.median(delays) == pytest.approx(0.4, abs=0.01)
    assert 0.2 < np.percentile(delays, 5) < 0.3 < 0.55 < np.percentile(delays, 95) < 0.7
    assert max(delays) <= teacher.config.max_delay + 1e-9


def test_one_dimension_feedback_never_corrects_two_and_picks_the_larger_error():
    teacher = SimulatedTeacher(TeacherConfig(alpha=1.0, tau=0.0, one_dimension=True), np.random.default_rng(0))
    rng = np.random.default_rng(3)
    for step in range(500):
        agent, oracle = rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2)
        h = teacher.feedback(agent, oracle, step)
        assert np.count_nonzero(h) == 1
        larger = int(np.argmax(np.abs(oracle - agent)))
        assert h[larger] == np.sign(oracle - agent)[larger]


def test_bursts_hold_a_correction_for_a_while_and_keep_the_mean_rate():
    config = TeacherConfig(alpha=0.6, tau=0.0, burst_seconds=0.5)
    teacher = SimulatedTeacher(config, np.random.default_rng(0), period=0.1)
    given = np.array([np.any(teacher.feedback(np.zeros(2), np.ones(2), step)) for step in range(40000)])
    assert given.mean() == pytest.approx(0.6, abs=0.03)
    starts = np.flatnonzero(np.diff(given.astype(int)) == 1)
    ends = np.flatnonzero(np.diff(given.astype(int)) == -1)
    lengths = ends[ends > starts[0]][:len(starts) - 1] - starts[:len(starts) - 1]
    assert lengths.mean() * 0.1 == pytest.approx(0.5, rel=0.15)
    # Within a burst the first correction is held, whatever the agent does meanwhile.
    held = SimulatedTeacher(config, np.random.default_rng(1), period=0.1)
    answers = [held.feedback(np.full(2, x), np.zeros(2), step) for step, x in enumerate(np.linspace(-1, 1, 400))]
    runs = [answers[i].tolist() == answers[i - 1].tolist() for i in range(1, 400)
            if np.any(answers[i]) and np.any(answers[i - 1])]
    assert all(runs)


def test_fatigue_lowers_the_rate_with_the_corrections_given():
    teacher = SimulatedTeacher(TeacherConfig(alpha=1.0, tau=0.0, fatigue=0.01), np.random.default_rng(0))
    assert teacher.feedback_probability(0) == 1.0
    for step in range(100):
        teacher.feedback(np.zeros(2), np.ones(2), step)
    assert teacher.feedback_probability(100) == pytest.approx(math.exp(-0.01 * teacher.given))
    assert teacher.given < 100


def test_a_teacher_with_every_imperfection_continues_exactly_after_a_state_round_trip():
    config = TeacherConfig(alpha=0.6, tau=1e-4, delay=0.3, delay_spread=0.3, one_dimension=True, burst_seconds=0.4,
                           flip_probability=0.1, dead_zone=0.02, fatigue=0.001)
    rng = np.random.default_rng(7)
    trajectory = [(rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2)) for _ in range(300)]
    whole = SimulatedTeacher(config, np.random.default_rng(0), period=0.1)
    expected = [whole.feedback(a, o, step).tolist() for step, (a, o) in enumerate(trajectory)]
    first = SimulatedTeacher(config, np.random.default_rng(0), period=0.1)
    answers = [first.feedback(a, o, step).tolist() for step, (a, o) in enumerate(trajectory[:137])]
    second = SimulatedTeacher(config, np.random.default_rng(99), period=0.1)
    second.load_state_dict(first.state_dict())
    answers += [second.feedback(a, o, step + 137).tolist() for step, (a, o) in enumerate(trajectory[137:])]
    assert answers == expected


def test_the_ideal_teacher_draws_what_it_always_drew():
    # The imperfections draw nothing when off: the paper's teacher's stream is unchanged.
    teacher = SimulatedTeacher(TeacherConfig(), np.random.default_rng(5))
    rng = np.random.default_rng(5)
    for step in range(200):
        given = rng.random() < teacher.feedback_probability(step)
        flips = rng.random(2)
        h = teacher.feedback(np.zeros(2), np.array([0.5, -0.5]), step)
        assert h.tolist() == ([1, -1] if given else [0, 0]) and flips.shape == (2,)
