"""COACH (Algorithm 1) and D-COACH on state observations, on fake envs: no MuJoCo."""

import math

import numpy as np
import pytest
import torch

from dcoach import (AgentConfig, CoachAgent, CoachConfig, ConfigError, DCoachAgent, RBFPolicy, load_policy,
                    make_agent, save_policy)
from fake_env import PointEnv, SquareEnv, teach


def test_coach_update_matches_algorithm_1_by_hand():
    # One state dimension, centres at 0 and 1 with standard deviation 1, e = 0.5, beta = 0.4.
    config = CoachConfig(error_magnitude=0.5, human_learning_rate=0.4, rbf_per_dimension=2, rbf_width=1.0)
    agent = CoachAgent(np.array([0.0]), np.array([1.0]), action_size=2, config=config)

    def f(s):
        g0, g1 = math.exp(-0.5 * s ** 2), math.exp(-0.5 * (s - 1) ** 2)
        return [g0 / (g0 + g1), g1 / (g0 + g1)]

    np.testing.assert_allclose(agent.policy.features(np.array([0.25])), f(0.25))
    # Step 1 at s = 0.25, h = (+1, 0): psi_0 = beta (1 - 0) f; alpha = |psi_0 . f|; w_0 = alpha e f.
    a, b = f(0.25)
    psi0 = [0.4 * a, 0.4 * b]
    alpha = abs(psi0[0] * a + psi0[1] * b)
    w0 = [alpha * 0.5 * a, alpha * 0.5 * b]
    stats = agent.learn(np.array([0.25]), np.zeros(2), np.array([1, 0]))
    assert stats.corrected and stats.updates == 1
    np.testing.assert_allclose(agent.human_model, [psi0, [0.0, 0.0]], atol=1e-12)
    np.testing.assert_allclose(agent.policy.weights, [w0, [0.0, 0.0]], atol=1e-12)
    # Step 2 at s = 0.75, h = (-1, +1).
    c, d = f(0.75)
    H0 = psi0[0] * c + psi0[1] * d
    psi0 = [psi0[0] + 0.4 * (-1 - H0) * c, psi0[1] + 0.4 * (-1 - H0) * d]
    alpha0 = abs(psi0[0] * c + psi0[1] * d)
    w0 = [w0[0] - alpha0 * 0.5 * c, w0[1] - alpha0 * 0.5 * d]
    psi1 = [0.4 * c, 0.4 * d]  # H_1 was 0
    alpha1 = abs(psi1[0] * c + psi1[1] * d)
    w1 = [alpha1 * 0.5 * c, alpha1 * 0.5 * d]
    agent.learn(np.array([0.75]), np.zeros(2), np.array([-1, 1]))
    np.testing.assert_allclose(agent.human_model, [psi0, psi1], atol=1e-12)
    np.testing.assert_allclose(agent.policy.weights, [w0, w1], atol=1e-12)
    np.testing.assert_allclose(agent.act(np.array([0.5])), np.clip(np.array([w0, w1]) @ f(0.5), -1, 1), rtol=1e-6)
    # No correction: nothing learnt, the step still counts (the teacher's schedule uses it).
    before = agent.policy.weights.copy()
    assert not agent.learn(np.array([0.5]), np.zeros(2), np.zeros(2)).corrected
    assert np.array_equal(before, agent.policy.weights) and agent.step == 3


def test_rbf_grid_covers_the_chosen_dimensions_of_the_observation_bounds():
    policy = RBFPolicy.grid(np.array([-1, -2, -3.0]), np.array([1, 2, 3.0]), 2,
                            CoachConfig(rbf_per_dimension=3, rbf_dimensions="0,2"))
    assert policy.feature_count == 9
    np.testing.assert_allclose(policy.centres, [[-1, 0, 1], [-3, 0, 3]])
    features = policy.features(np.array([0.0, 5.0, 3.0]))  # dimension 1 is not covered
    assert features.sum() == pytest.approx(1.0) and features.argmax() == 1 * 3 + 2
    with pytest.raises(ConfigError, match="beyond the state's 3"):
        RBFPolicy.grid(np.zeros(3), np.ones(3), 2, CoachConfig(rbf_dimensions="1,3"))
    with pytest.raises(ConfigError, match="comma-separated"):
        CoachConfig(rbf_dimensions="x,y")


def test_coach_learns_on_the_fake_state_env():
    env = PointEnv()
    agent = CoachAgent.for_space(env.observation_space, 2, CoachConfig(rbf_dimensions="0,1"))
    errors = teach(agent, env, 2000)
    # The untaught policy (all zero) is off by E|p| = 0.77 for p uniform in [-1, 1]^2.
    assert np.mean(errors[:3]) > 0.3 and np.mean(errors[-200:]) < 0.25, (errors[:3], np.mean(errors[-200:]))


def test_dcoach_on_states_is_the_head_alone_and_learns():
    env = PointEnv()
    agent = make_agent(env.observation_space, 2, AgentConfig(variant="C"), seed=0)
    assert isinstance(agent, DCoachAgent) and agent.network.decoder is None
    assert not list(agent.network.encoder.parameters())
    assert agent.buffer.images.dtype == np.float32 and agent.network.latent_size == 4
    errors = teach(agent, env, 1500)
    first, last = np.mean(errors[:100]), np.mean(errors[-200:])
    assert last < 0.5 * first, (first, last)


@pytest.mark.parametrize("variant", ["A", "B", "basic"])
def test_variants_that_train_an_autoencoder_are_refused_on_states(variant):
    with pytest.raises(ConfigError, match="on --obs state use one of C, coach"):
        make_agent(PointEnv().observation_space, 2, AgentConfig(variant=variant))


def test_coach_is_refused_on_images():
    with pytest.raises(ConfigError, match="use --obs state with --variant coach"):
        make_agent(SquareEnv().observation_space, 2, AgentConfig(variant="coach"))
    with pytest.raises(ConfigError, match="CoachAgent"):
        DCoachAgent((4,), 2, AgentConfig(variant="coach"))


def test_coach_state_dict_continues_exactly():
    env = PointEnv()
    reference = CoachAgent.for_space(env.observation_space, 2, CoachConfig())
    teach(reference, env, 200)
    copy = CoachAgent.for_space(env.observation_space, 2, CoachConfig())
    copy.load_state_dict(reference.state_dict())
    assert teach(reference, PointEnv(), 100, seed=4) == teach(copy, PointEnv(), 100, seed=4)
    assert np.array_equal(reference.human_model, copy.human_model)


def test_policy_checkpoints_record_their_kind(tmp_path):
    env = PointEnv()
    coach = CoachAgent.for_space(env.observation_space, 2, CoachConfig())
    teach(coach, env, 100)
    save_policy(tmp_path / "coach.pt", coach.policy, "point", metadata={"variant": "coach"})
    policy, metadata = load_policy(tmp_path / "coach.pt", task="point")
    assert isinstance(policy, RBFPolicy) and metadata["kind"] == "coach-rbf" and metadata["variant"] == "coach"
    state = env.reset(seed=3)[0]
    np.testing.assert_array_equal(policy.act(state), coach.act(state))

    dcoach = DCoachAgent((4,), 2, AgentConfig(variant="C"))
    save_policy(tmp_path / "net.pt", dcoach.policy, "point")
    network, metadata = load_policy(tmp_path / "net.pt")
    assert metadata["kind"] == "dcoach-network" and network.obs_shape == (4,)
    assert all(torch.equal(a, b) for a, b in zip(network.state_dict().values(), dcoach.network.state_dict().values()))
