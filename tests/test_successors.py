"""The method's successors, BD-COACH and CLIC-Explicit: their losses do what they claim, they learn
on the fake envs, and they are taught, resumed and replayed through the commands."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from dcoach import AgentConfig, make_agent
from dcoach.bd_coach import BDCoachAgent
from dcoach.clic import CLICAgent, cone_cost, desired_set_cost, half_space_cost, orthogonal_directions
from dcoach.errors import ConfigError, SessionError
from dcoach.session import SessionStore
from fake_env import BoundedSquareEnv, PointEnv, teach
from tasks.replay import refuse_replay, replay_session
from tasks.teach import run_teaching_command

FAST = ["--teacher", "sim", "--quiet", "--torch-threads", "1", "--episode-seconds", "3"]


def rows(*values) -> torch.Tensor:
    return torch.tensor(values, dtype=torch.float32)


# -- CLIC's desired set ----------------------------------------------------------------------------
def test_the_half_space_cost_is_zero_inside_and_the_scaled_distance_to_it_outside():
    """For the correction h of a with d = e h and anchor gamma, the desired half-space is
    d . (a' - a) >= gamma |d|^2 / 2; outside, the cost is 2 gamma times the shortfall."""
    e, gamma = torch.tensor(0.3), 0.3
    a, h = rows([0.1, -0.2]), rows([1.0, -1.0])
    d = e * h
    rng = np.random.default_rng(0)
    for _ in range(50):
        pi = a + torch.from_numpy(rng.uniform(-1, 1, (1, 2)).astype(np.float32))
        shortfall = gamma * (d ** 2).sum() / 2 - (d * (pi - a)).sum()
        cost = half_space_cost(pi, a, h, e, gamma)
        expected = 2 * gamma * max(0.0, float(shortfall))
        assert cost.item() == pytest.approx(expected, abs=1e-6)
    assert half_space_cost(a, a, h, e, gamma).item() > 0  # staying put is outside
    assert half_space_cost(a + d, a, h, e, gamma).item() == 0.0  # the label a + e h is inside


@pytest.mark.parametrize("size", [2, 3])
def test_the_counterexamples_bound_the_desired_set_to_a_cone_about_h(size):
    """Zero on the label and far along d (inside the cone from the anchor), positive behind the
    anchor and far off to the side of d, for 2 and 3 action dimensions."""
    e, gamma, angle = torch.tensor(0.3), 0.3, 90.0
    a = torch.zeros(1, size)
    h = torch.ones(1, size)
    h[0, -1] = -1.0
    d = e * h
    side = orthogonal_directions(h)[:, 0, :]
    assert torch.allclose((side * h).sum(1), torch.zeros(1), atol=1e-6)
    assert torch.allclose(side.norm(dim=1), torch.ones(1), atol=1e-6)
    for inside in (a + d, a + 3 * d, a + d + 0.3 * d.norm() * side):  # 23 deg off d from the anchor: inside 45
        assert desired_set_cost(inside, a, h, e, gamma, angle).item() == pytest.approx(0.0, abs=1e-7)
    for outside in (a, a - d, a + d + 2 * d.norm() * side):  # behind, against, 71 deg off d
        assert desired_set_cost(outside, a, h, e, gamma, angle).item() > 1e-4
    # a narrower cone (the reference's 30 deg: +-15) excludes what the 90 deg one let in
    assert cone_cost(a + d + 0.6 * d.norm() * side, a, h, e, gamma, 30.0).item() > 0.0
    assert cone_cost(a + d + 0.6 * d.norm() * side, a, h, e, gamma, 90.0).item() == pytest.approx(0.0, abs=1e-7)


def test_minimising_the_clic_cost_moves_an_action_into_the_desired_set_and_stops_there():
    e, gamma = torch.tensor(0.3), 0.3
    a, h = rows([0.0, 0.0]), rows([1.0, 0.0])
    pi = a.clone().requires_grad_(True)
    optimiser = torch.optim.SGD([pi], lr=0.01)
    for _ in range(300):
        optimiser.zero_grad()
        desired_set_cost(pi, a, h, e, gamma, 90.0).sum().backward()
        optimiser.step()
    moved = pi.detach()[0]
    assert desired_set_cost(pi.detach(), a, h, e, gamma, 90.0).item() == pytest.approx(0.0, abs=1e-6)
    assert moved[0] >= gamma * 0.3 - 1e-3 and abs(moved[1]) < 1e-3  # past the anchor a + gamma e h, along h
    assert moved[0] < 0.3  # it stops once inside rather than going on to the label a + e h


# -- BD-COACH's teacher model ----------------------------------------------------------------------
def test_bd_coachs_teacher_model_learns_the_sign_of_h_on_a_toy_batch():
    """On states p (the teacher's action) and actions a, h = sign(p - a): H predicts its sign on
    new pairs once trained on the buffer's corrections, and not before."""
    env = PointEnv()
    agent = make_agent(env.observation_space, env.action_space, AgentConfig(variant="bd-coach"), seed=0)
    assert isinstance(agent, BDCoachAgent)
    rng = np.random.default_rng(0)

    def pairs(count):
        states = rng.uniform(-1, 1, (count, 4)).astype(np.float32)
        actions = rng.uniform(-1, 1, (count, 2)).astype(np.float32)
        return states, actions, np.sign(states[:, :2] - actions).astype(np.float32)

    def agreement(states, actions, h):
        with torch.no_grad():
            predicted = agent.predicted_h(torch.from_numpy(states), torch.from_numpy(actions)).numpy()
        return float(np.mean(np.sign(predicted) == h))

    train, test = pairs(256), pairs(256)
    before = agreement(*test)
    for _ in range(600):
        index = rng.integers(0, 256, 32)
        agent._optimise(train[0][index], train[1][index], train[2][index], current=True)
    after = agreement(*test)
    assert before < 0.7 and after > 0.9, (before, after)


def test_bd_coach_relabels_replayed_images_with_its_teacher_model():
    """A batch update moves the policy by e H(o, pi(o)): with H's output pinned to +1, the policy's
    outputs rise on the batch's observations, although the stored h said -1."""
    env = PointEnv()
    agent = make_agent(env.observation_space, env.action_space,
                       AgentConfig(variant="bd-coach", buffer_min_size=1), seed=0)
    with torch.no_grad():
        last = agent.teacher_model.layers[-1]
        last.weight.zero_()
        last.bias.fill_(1.0)
    states = np.random.default_rng(1).uniform(-1, 1, (8, 4)).astype(np.float32)
    for state in states:
        agent.buffer.append(state, np.zeros(2), action=np.zeros(2), h=-np.ones(2))
    before = np.stack([agent.act(state) for state in states])
    for _ in range(30):
        agent._batch_update()
    after = np.stack([agent.act(state) for state in states])
    assert np.all(after > before + 0.05), after - before


@pytest.mark.parametrize("variant", ["bd-coach", "clic"])
def test_the_successors_learn_on_states_and_on_bounded_images(variant):
    errors = teach(make_agent(PointEnv().observation_space, 2, AgentConfig(variant=variant), seed=0), PointEnv(), 900)
    first, last = np.mean(errors[:100]), np.mean(errors[-200:])
    assert last < 0.6 * first, (first, last)
    env = BoundedSquareEnv()
    agent = make_agent(env.observation_space, env.action_space, AgentConfig(variant=variant), seed=0)
    for _ in range(30):
        action = agent.act(env.reset()[0])
        assert np.all(action >= env.LOW) and np.all(action <= env.HIGH)
    teach(agent, env, 40)  # the 3-D cone and the bounds' mapping run
    assert agent.updates > 40


@pytest.mark.parametrize("variant", ["bd-coach", "clic"])
def test_the_successors_refuse_labels_credit_and_a_label_only_buffer(variant):
    env = PointEnv()
    agent = make_agent(env.observation_space, env.action_space, AgentConfig(variant=variant), seed=0)
    with pytest.raises(ConfigError, match="not from labels"):
        agent.learn_from_label(np.zeros(4, np.float32), np.zeros(2, np.float32))
    with pytest.raises(ConfigError, match="built for the D-COACH variants"):
        AgentConfig(variant=variant, credit_window=0.5)
    labels_only = make_agent(env.observation_space, env.action_space, AgentConfig(variant="C"), seed=0)
    with pytest.raises(ConfigError, match="keeps labels only"):
        agent.buffer.load_state_dict(labels_only.buffer.state_dict())


def test_the_successors_state_continues_exactly():
    env = PointEnv()
    for variant in ("bd-coach", "clic"):
        agent = make_agent(env.observation_space, env.action_space, AgentConfig(variant=variant), seed=3)
        teach(agent, env, 80)
        copy = make_agent(env.observation_space, env.action_space, AgentConfig(variant=variant), seed=9)
        copy.load_state_dict(agent.state_dict())
        teach(agent, env, 40, seed=5)
        teach(copy, env, 40, seed=5)
        state = np.linspace(-1, 1, 4).astype(np.float32)
        np.testing.assert_array_equal(agent.act(state), copy.act(state))
        if isinstance(agent, BDCoachAgent):
            for mine, theirs in zip(agent.teacher_model.parameters(), copy.teacher_model.parameters()):
                torch.testing.assert_close(mine, theirs, rtol=0, atol=0)


# -- through the commands --------------------------------------------------------------------------
@pytest.mark.parametrize("variant", ["bd-coach", "clic"])
def test_a_successor_is_taught_resumed_and_replayed_on_the_reacher(tmp_path, variant):
    folder = tmp_path / "session"
    first = run_teaching_command("reacher", [*FAST, "--variant", variant, "--minutes", "0.05",
                                             "--session", str(folder)])
    assert first.variant == variant and first.corrections > 0
    resumed = run_teaching_command("reacher", [*FAST, "--resume", str(folder), "--minutes", "0.08"])
    store, state = SessionStore.open(folder)
    corrections = store.corrections()
    e = store.manifest["settings"]["agent"]["error_magnitude"]
    np.testing.assert_allclose(corrections["label"], np.clip(corrections["action"] + e * corrections["h"], -1, 1),
                               atol=1e-6)
    assert state["agent"]["buffer"]["h"].shape == (len(corrections["h"]), 2)
    assert state["agent"]["updates"] > len(corrections["h"])  # batch updates ran, past k corrections
    replayed = replay_session(folder, out=tmp_path / "replay", episodes=1)
    assert replayed["variant"] == variant and replayed["corrections"] == resumed.corrections
    assert replayed["mean_cost"] == replayed["session_mean_cost"]  # rebuilt exactly from h and the actions


def test_replay_crosses_between_the_successors_and_refuses_the_label_variants(tmp_path):
    refuse_replay(tmp_path, "bd-coach", "clic")
    refuse_replay(tmp_path, "clic", "bd-coach")
    with pytest.raises(SessionError, match="BD-COACH and CLIC learn from h and the actions it corrected"):
        refuse_replay(tmp_path, "clic", "A")
    with pytest.raises(SessionError, match="BD-COACH and CLIC learn from h"):
        refuse_replay(tmp_path, "A", "bd-coach")


@pytest.mark.parametrize("variant", ["bd-coach", "clic"])
def test_a_successor_teaches_the_car(tmp_path, variant):
    summary = run_teaching_command("car_racing", ["--teacher", "sim", "--quiet", "--torch-threads", "1",
                                                  "--variant", variant, "--minutes", "0.05", "--episode-steps", "60",
                                                  "--out", str(tmp_path / "car")])
    assert summary.variant == variant and summary.corrections > 0 and summary.steps > 0


@pytest.mark.parametrize("mapping", ["scaled", "clipped"])
def test_the_teacher_model_sees_actions_in_the_heads_units_under_either_mapping(mapping):
    from dcoach.networks import NetworkConfig
    env = BoundedSquareEnv()
    agent = make_agent(env.observation_space, env.action_space,
                       AgentConfig(variant="bd-coach", network=NetworkConfig(action_mapping=mapping)), seed=0)
    t = torch.tensor([[-1.0, -1.0, -1.0], [0.0, 0.5, -0.5], [1.0, 1.0, 1.0]])
    torch.testing.assert_close(agent.network.to_head_units(agent.network.to_fitted(t)), t)
    if mapping == "scaled":  # the bounds' ends are the tanh's ends
        torch.testing.assert_close(agent.network.to_head_units(torch.from_numpy(env.HIGH)[None]), torch.ones(1, 3))
