"""Credit assignment for a delayed teacher: the delay distribution, the learner's side, the log."""

import numpy as np
import pytest
import torch

from dcoach import AgentConfig, ConfigError, DCoachAgent, SimulatedTeacher, TeacherConfig
from dcoach.credit import CreditHistory, CreditWindow
from dcoach.session import CorrectionLog, TeachingSession
from fake_env import SquareEnv
from tasks.replay import replay_corrections


def test_the_window_spreads_credit_uniformly_over_the_delays_it_covers():
    weights = CreditWindow(window=0.8, start=0.2, period=0.1).weights()
    assert weights.shape == (9,) and weights.sum() == pytest.approx(1.0)
    assert np.all(weights[:2] == 0)  # nobody reacts within 0.15 s
    np.testing.assert_allclose(weights[2:], np.array([0.5, 1, 1, 1, 1, 1, 0.5]) / 6)
    one = CreditWindow(window=0.4, start=0.4, period=0.1).weights()
    assert one.tolist() == [0, 0, 0, 0, 1]  # a fixed delay: the one step it falls on
    with pytest.raises(ConfigError, match=r"credit_start must lie in \[0, credit_window\]"):
        CreditWindow(window=0.3, start=0.5, period=0.1)


def test_the_history_credits_only_the_current_episode_newest_first():
    history = CreditHistory(CreditWindow(window=0.3, start=0.1, period=0.1))
    assert history.credited() is None
    for value in range(6):
        history.push(np.full((2, 2, 3), value, np.uint8), np.array([value, 0], np.float32))
    credited = history.credited()
    assert [int(o[0, 0, 0]) for o in credited.observations] == [4, 3, 2]  # delays 1, 2, 3 steps
    np.testing.assert_allclose(credited.weights, [0.25, 0.5, 0.25])  # 0.05, 0.1, 0.05 s of [0.1, 0.3]
    history.clear()
    history.push(np.zeros((2, 2, 3), np.uint8), np.zeros(2, np.float32))
    history.push(np.ones((2, 2, 3), np.uint8), np.ones(2, np.float32))
    credited = history.credited()  # only one step before the current in this episode
    assert len(credited.weights) == 1 and credited.weights[0] == 1.0


def images(count, rng):
    return rng.integers(0, 255, size=(count, 32, 32, 3), dtype=np.uint8)


def test_a_credited_correction_updates_the_policy_on_the_delayed_observations():
    rng = np.random.default_rng(0)
    agent = DCoachAgent((32, 32, 3), 2, AgentConfig(variant="C", credit_window=0.3, credit_start=0.2), seed=0)
    history = CreditHistory(CreditWindow(0.3, 0.2, 0.1))
    seen = images(6, rng)
    actions = [agent.act(image) for image in seen]
    for image, action in zip(seen, actions):
        history.push(image, action)
    past = seen[-3]  # two steps back (0.2-0.25 s of the window) and three back (0.25-0.3 s): half each
    before = agent.network.act(past)
    stats = agent.learn(seen[-1], actions[-1], np.array([1, -1], np.int8), history.credited())
    assert stats.corrected and stats.credited is not None
    np.testing.assert_array_equal(stats.credited.observations, seen[[-3, -4]])
    np.testing.assert_allclose(stats.credited.weights, [0.5, 0.5])
    np.testing.assert_allclose(stats.credited.labels, np.clip(np.stack(actions)[[-3, -4]] + [0.3, -0.3], -1, 1))
    np.testing.assert_array_equal(agent.buffer.ordered()[0], seen[[-3, -4]])  # not the current image
    np.testing.assert_allclose(agent.buffer.weights[:2], [0.5, 0.5])
    after = agent.network.act(past)
    assert after[0] > before[0] and after[1] < before[1]  # moved towards its label


def test_credit_assignment_is_refused_where_it_has_no_meaning():
    for variant in ("coach", "hg-dagger"):
        with pytest.raises(ConfigError, match="built for the D-COACH variants"):
            AgentConfig(variant=variant, credit_window=0.8)
    with pytest.raises(ConfigError, match="credit_start in"):
        AgentConfig(credit_window=0.1, credit_start=0.2)


def test_a_session_with_a_delayed_teacher_logs_credited_rows_and_replays_exactly():
    env = SquareEnv()
    config = AgentConfig(variant="C", credit_window=0.8, buffer_min_size=5)
    teacher = SimulatedTeacher(TeacherConfig(alpha=1.0, tau=0.0, delay=0.4), np.random.default_rng(0), period=0.1)
    session = TeachingSession(env, DCoachAgent(env.observation_space.shape, 2, config, seed=3), teacher, seed=0)
    log = CorrectionLog()
    seen = []
    for _ in range(60):
        event = session.step()
        seen.append(event.observation)
        log.on_step(event)
    rows = log.take()
    corrections = len(np.unique(rows["agent_step"]))
    assert corrections == session.corrections and len(rows["step"]) > 5 * corrections  # up to 7 steps each
    for step in np.unique(rows["step"]):
        mine = rows["step"] == step
        assert rows["weight"][mine].sum() == pytest.approx(1.0)
        # Each row's image is the one the agent saw 2 to 8 steps before the correction (the latest such).
        back = [step - max(i for i, image in enumerate(seen[:step + 1]) if np.array_equal(image, row))
                for row in rows["image"][mine]]
        assert sorted(back) == list(range(2, 2 + len(back))) and max(back) <= 8
    replayed = DCoachAgent(env.observation_space.shape, 2, config, seed=3)
    replay_corrections(replayed, rows, session.agent.step, credited=True)
    for a, b in zip(replayed.network.state_dict().values(), session.agent.network.state_dict().values()):
        assert torch.equal(a, b)
