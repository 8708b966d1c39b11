"""HG-DAgger: the teacher takes over instead of correcting, and the network learns its actions."""

import numpy as np

from dcoach import AgentConfig, DCoachAgent, SimulatedTeacher, TeacherConfig
from dcoach.agent import DATASET_CAPACITY
from dcoach.session import TeachingSession
from fake_env import SquareEnv


def control(teacher, gaps):
    """Whether the teacher is in control at each step for an agent `gap` away from it on one dimension."""
    return [teacher.intervene(np.array([0.0, 0.0]), np.array([gap, 0.0]), np.zeros(2), step) is not None
            for step, gap in enumerate(gaps)]


def test_the_teacher_takes_over_past_the_takeover_gap_and_hands_back_under_the_handback_gap():
    gaps = [0.1, 0.35, 0.25, 0.15, 0.05, 0.25, 0.4, -0.5, 0.0]
    teacher = SimulatedTeacher(TeacherConfig(takeover=0.3, handback=0.1), np.random.default_rng(0))
    assert control(teacher, gaps) == [False, True, True, True, False, False, True, True, False]
    late = SimulatedTeacher(TeacherConfig(takeover=0.3, handback=0.1, delay=0.2), np.random.default_rng(0), period=0.1)
    assert control(late, gaps) == [False, False, False, True, True, True, False, False, True]  # two steps late
    teacher.in_control = True
    restored = SimulatedTeacher(TeacherConfig(takeover=0.3, handback=0.1), np.random.default_rng(1))
    restored.load_state_dict(teacher.state_dict())
    assert control(restored, [0.2]) == [True]


def test_a_late_teacher_drives_with_what_it_saw_then_unless_told_to_drive_on_the_present():
    """In control, a teacher 0.2 s late executes the oracle's action of two steps before (a
    person's hand lags their eyes); with drives_late off, the present oracle action; a session
    saved before the setting existed resumes as it ran then (the present)."""
    from dcoach.config_io import config_from_dict
    oracles = [np.array([0.5 + 0.01 * step, 0.0]) for step in range(8)]  # always far from the agent: in control

    def driven(config):
        teacher = SimulatedTeacher(config, np.random.default_rng(0), period=0.1)
        return [teacher.intervene(np.zeros(2), oracle, np.zeros(2), step) for step, oracle in enumerate(oracles)]
    late = driven(TeacherConfig(delay=0.2))
    assert late[:2] == [None, None]  # it has not seen enough yet to take over
    for step in range(2, 8):
        np.testing.assert_allclose(late[step], oracles[step - 2])
    present = driven(TeacherConfig(delay=0.2, drives_late=False))
    for step in range(2, 8):
        np.testing.assert_allclose(present[step], oracles[step])
    assert config_from_dict(TeacherConfig, {"delay": 0.2}).drives_late is False


def test_the_teacher_drives_while_it_intervenes_and_its_actions_are_the_labels():
    env = SquareEnv()
    agent = DCoachAgent(env.observation_space.shape, 2, AgentConfig(variant="hg-dagger", buffer_min_size=5), seed=0)
    assert agent.buffer.capacity >= DATASET_CAPACITY  # K = 1000 asked: every label is kept all the same
    teacher = SimulatedTeacher(TeacherConfig(takeover=0.3, handback=0.1), np.random.default_rng(0))
    session = TeachingSession(env, agent, teacher, seed=0)
    labels, intervened, free = [], 0, 0
    for _ in range(300):
        oracle = session.info["teacher_action"]
        event = session.step()
        if event.label is not None:
            intervened += 1
            np.testing.assert_array_equal(event.action, oracle)  # the teacher's action was executed
            np.testing.assert_array_equal(event.label, oracle)
            labels.append(oracle)
        else:
            free += 1
            assert np.max(np.abs(event.action - oracle)) <= 0.3  # the agent kept control: within the gap
    assert intervened == session.corrections == len(agent.buffer) and free > 0 and intervened > 0
    np.testing.assert_array_equal(agent.buffer.ordered()[1], np.stack(labels))  # every label kept, in order
    assert len(agent.ae_errors) == 0  # no autoencoder cost
