import math

import numpy as np
import pytest

from dcoach import ConfigError, SimulatedTeacher, TeacherConfig
from dcoach.teacher_noise import largest_group, parse_groups, rotated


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


@pytest.mark.parametrize("values, message", [
    ({"alpha": 1.5}, "alpha must lie in"), ({"tau": -1.0}, "tau must be"), ({"dead_zone": -0.1}, "dead_zone must be"),
    ({"flip_probability": 2.0}, "flip_probability must lie in"), ({"flip_probability": -0.1}, "in \\[0, 1\\], got -0.1"),
    ({"direction_noise": -5.0}, "angle in degrees from 0 to 180, got -5"), ({"direction_noise": 200.0}, "0 to 180"),
    ({"direction_bias": 15.0}, "give --teacher-direction-noise too"),
    ({"magnitude_noise": -1.0}, "0 \\(none\\) or above 0.001, got -1"), ({"magnitude_noise": 0.0005}, "above 0.001"),
    ({"action_noise": -0.5}, "action_noise must be a number >= 0"),
    ({"feedback_threshold": math.nan}, "feedback_threshold must be a number >= 0"),
    ({"feedback_groups": ((0,), (0, 1))}, "each in one group at most"), ({"feedback_groups": ((),)}, "e.g. 0\\|1,2"),
    ({"feedback_groups": ((-1,),)}, "integers >= 0")])
def test_out_of_range_settings_are_refused_saying_what_is_allowed(values, message):
    with pytest.raises(ConfigError, match=message):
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


def exact(**values) -> SimulatedTeacher:
    """A teacher that corrects every step (alpha 1, tau 0), with the imperfections `values`."""
    return SimulatedTeacher(TeacherConfig(alpha=1.0, tau=0.0, **values), np.random.default_rng(0))


def test_a_rotation_by_90_degrees_turns_a_2d_correction_square_to_itself_and_keeps_its_length():
    assert rotated(np.array([2.0, 0.0]), math.pi / 2, np.array([0.3, 1.0])) == pytest.approx([0.0, 2.0])
    assert rotated(np.array([2.0, 0.0]), math.pi / 2, np.array([0.3, -1.0])) == pytest.approx([0.0, -2.0])
    assert rotated(np.array([1.0, 1.0]), math.pi / 4, np.array([-1.0, 1.0])) == pytest.approx([0.0, math.sqrt(2)])
    teacher = exact(direction_noise=90.0, absolute=True)
    agent, oracle = np.array([0.1, 0.2]), np.array([0.5, 0.2])
    for step in range(50):
        turned = teacher.give_action(agent, oracle, step) - agent
        assert np.dot(turned, oracle - agent) == pytest.approx(0.0, abs=1e-6)
        assert np.linalg.norm(turned) == pytest.approx(0.4, rel=1e-5)
    # A relative correction is the signs of the turned one: along the other axis only.
    h = exact(direction_noise=90.0).feedback(agent, oracle, 0)
    assert h[0] == 0 and abs(h[1]) == 1


def test_a_biased_direction_noise_turns_by_the_angle_plus_or_minus_the_bias():
    teacher = exact(direction_noise=30.0, direction_bias=15.0, absolute=True)
    agent, oracle = np.zeros(3), np.array([0.3, -0.2, 0.4])
    angles = []
    for step in range(400):
        given = teacher.give_action(agent, oracle, step).astype(np.float64)
        cosine = np.dot(given, oracle) / np.linalg.norm(given) / np.linalg.norm(oracle)
        angles.append(math.degrees(math.acos(min(1.0, cosine))))
    assert sorted({round(angle, 2) for angle in angles}) == [15.0, 45.0]
    assert np.mean(np.round(angles) == 45.0) == pytest.approx(0.5, abs=0.08)


def test_magnitude_noise_scales_the_correction_by_a_uniform_draw_and_keeps_its_direction():
    teacher = exact(magnitude_noise=2.0, absolute=True)
    agent, oracle = np.array([0.0, 0.1]), np.array([0.4, -0.2])
    scales = []
    for step in range(4000):
        offset = teacher.give_action(agent, oracle, step).astype(np.float64) - agent
        scale = np.linalg.norm(offset) / 0.5
        assert offset / np.linalg.norm(offset) == pytest.approx([0.8, -0.6], abs=1e-4)
        scales.append(scale)
    assert 0.001 - 1e-5 <= min(scales) and max(scales) <= 2.0 + 1e-5
    assert np.mean(scales) == pytest.approx(1.0005, abs=0.03)  # U(0.001, 2): mean 1.0005, sd 0.577
    assert np.std(scales) == pytest.approx(1.999 / math.sqrt(12), abs=0.02)


def test_gaussian_noise_on_the_teachers_action_has_sigma_a_fraction_of_the_difference():
    teacher = exact(action_noise=0.5, absolute=True)
    agent, oracle = np.zeros(2), np.array([0.3, 0.4])  # |d| = 0.5: sigma 0.25
    noise = np.array([teacher.give_action(agent, oracle, step) - oracle for step in range(4000)])
    assert noise.mean(axis=0) == pytest.approx([0.0, 0.0], abs=0.015)
    assert noise.std(axis=0) == pytest.approx([0.25, 0.25], rel=0.05)


def test_the_threshold_drops_corrections_whose_difference_is_not_larger_than_it():
    teacher = exact(feedback_threshold=0.2)
    assert teacher.feedback(np.zeros(2), np.array([0.12, -0.09]), 0).tolist() == [0, 0]  # |d| = 0.15
    assert teacher.feedback(np.zeros(2), np.array([0.2, 0.0]), 1).tolist() == [0, 0]  # |d| = 0.2: not above
    assert teacher.feedback(np.zeros(2), np.array([0.15, -0.15]), 2).tolist() == [1, -1]  # |d| = 0.21
    assert teacher.given == 1
    assert exact(feedback_threshold=0.2, absolute=True).give_action(np.zeros(2), np.array([0.1, 0.1]), 0) is None


def test_partial_feedback_corrects_the_group_with_the_largest_error_and_zeroes_the_rest():
    groups = exact(feedback_groups=((0,), (1, 2)))
    assert groups.feedback(np.zeros(3), np.array([0.1, 0.5, -0.2]), 0).tolist() == [0, 1, -1]
    assert groups.feedback(np.zeros(3), np.array([0.6, 0.3, -0.2]), 1).tolist() == [1, 0, 0]
    steering = exact(feedback_groups=((0,),))  # one group: always that one
    assert steering.feedback(np.zeros(3), np.array([-0.01, 0.9, 0.9]), 0).tolist() == [-1, 0, 0]
    assert largest_group(np.array([0.1, 0.5, -0.2]), ()).tolist() == [True, True, True]
    assert parse_groups("0|1,2") == ((0,), (1, 2)) and parse_groups("") == ()
    with pytest.raises(ConfigError, match="names action dimension 3; this task's actions have 3"):
        TeacherConfig(feedback_groups=((0,), (3,))).check_action_size(3)


def test_an_absolute_correction_is_the_teachers_action_and_the_agents_where_it_gives_none():
    teacher = exact(absolute=True)
    agent, oracle = np.array([0.1, -0.3, 0.5]), np.array([0.4, 0.2, 0.5])
    given = teacher.give_action(agent, oracle, 0)
    assert given.dtype == np.float32 and given == pytest.approx(oracle)
    partial = exact(absolute=True, feedback_groups=((0,), (1, 2)))
    assert partial.give_action(agent, oracle, 0) == pytest.approx([0.1, 0.2, 0.5])
    mistaken = exact(absolute=True, flip_probability=1.0)  # CLIC's wrong teacher: a - d
    assert mistaken.give_action(agent, oracle, 0) == pytest.approx([-0.2, -0.8, 0.5])
    silent = SimulatedTeacher(TeacherConfig(alpha=0.0, absolute=True), np.random.default_rng(0))
    assert silent.give_action(agent, oracle, 0) is None


def test_an_hg_dagger_teacher_drives_with_its_noisy_action_in_control():
    teacher = exact(takeover=0.3, handback=0.1, direction_noise=90.0)
    agent, oracle = np.array([0.0, 0.0]), np.array([0.6, 0.0])
    driven = teacher.intervene(agent, oracle, agent, 0)
    assert driven[0] == pytest.approx(0.0, abs=1e-6) and abs(driven[1]) == pytest.approx(0.6, rel=1e-5)


def test_a_noisy_teacher_continues_exactly_after_a_state_round_trip_in_both_kinds_of_correction():
    rng = np.random.default_rng(7)
    trajectory = [(rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)) for _ in range(200)]
    for absolute in (False, True):
        config = TeacherConfig(alpha=0.6, tau=1e-4, direction_noise=30.0, direction_bias=15.0, magnitude_noise=2.0,
                               action_noise=0.5, feedback_groups=((0,), (1, 2)), feedback_threshold=0.2,
                               burst_seconds=0.3, absolute=absolute)

        def answer(teacher, step, a, o):
            value = teacher.give_action(a, o, step) if absolute else teacher.feedback(a, o, step)
            return None if value is None else value.tolist()
        whole = SimulatedTeacher(config, np.random.default_rng(0))
        expected = [answer(whole, step, a, o) for step, (a, o) in enumerate(trajectory)]
        first = SimulatedTeacher(config, np.random.default_rng(0))
        answers = [answer(first, step, a, o) for step, (a, o) in enumerate(trajectory[:91])]
        second = SimulatedTeacher(config, np.random.default_rng(99))
        second.load_state_dict(first.state_dict())
        answers += [answer(second, step + 91, a, o) for step, (a, o) in enumerate(trajectory[91:])]
        assert answers == expected and any(answers) and answers.count(None) < len(answers)
