"""The learner on a tiny fake image environment: no MuJoCo anywhere."""

import numpy as np
import pytest
import torch

from dcoach import AgentConfig, ConfigError, DCoachAgent
from fake_env import SquareEnv, teach


def encoder_weights(agent: DCoachAgent) -> list[torch.Tensor]:
    return [p.detach().clone() for p in agent.network.encoder.parameters()]


@pytest.mark.parametrize("variant", ["A", "B", "C"])
def test_every_variant_learns_on_the_fake_env(variant):
    agent = DCoachAgent((32, 32, 3), 2, AgentConfig(variant=variant), seed=0)
    # After 600 steps the mean of the last 200 errors is 0.29-0.32 of the first 100's for every
    # variant (0.20-0.21 after 1500): well inside the bound, at 40% of the steps.
    errors = teach(agent, steps=600)
    first, last = np.mean(errors[:100]), np.mean(errors[-200:])
    assert last < 0.5 * first, (first, last)


def test_frozen_updates_leave_the_encoder_untouched_and_unfrozen_ones_change_it():
    agent = DCoachAgent((32, 32, 3), 2, AgentConfig(variant="A"), seed=0)
    teach(agent, steps=100)
    assert len(agent.buffer) >= agent.config.buffer_min_size
    images, labels = agent.buffer.sample(8, agent.rng)

    before = encoder_weights(agent)
    agent.encoder_frozen = False
    agent._update(images, labels, with_autoencoder=True)
    assert any(not torch.equal(a, b) for a, b in zip(before, encoder_weights(agent)))

    agent.encoder_frozen = True
    before = encoder_weights(agent)
    head_before = [p.detach().clone() for p in agent.network.head.parameters()]
    for _ in range(5):
        agent._update(images, labels, with_autoencoder=True)
        agent._update(images[:1], labels[:1], with_autoencoder=False)
    assert all(torch.equal(a, b) for a, b in zip(before, encoder_weights(agent)))
    assert any(not torch.equal(a, b) for a, b in zip(head_before, agent.network.head.parameters()))


def test_variant_a_freezes_once_reconstruction_is_good_and_b_never_does():
    config = dict(ae_threshold=1.0, ae_window=5)  # any error is "good"
    frozen_a = DCoachAgent((32, 32, 3), 2, AgentConfig(variant="A", **config), seed=0)
    teach(frozen_a, steps=200)
    assert frozen_a.encoder_frozen
    never = DCoachAgent((32, 32, 3), 2, AgentConfig(variant="B", **config), seed=0)
    teach(never, steps=200)
    assert not never.encoder_frozen


@pytest.mark.parametrize("optimizer", ["adam", "reference"])
def test_frozen_encoder_unfreezes_within_a_few_batch_updates_of_a_rise_in_the_error(optimizer):
    # Frozen on the fake env's images; then the buffer holds images it has never reconstructed
    # (noise): the error measured on every batch, frozen or not, unfreezes it at once.
    config = AgentConfig(variant="A", ae_threshold=0.05, ae_window=5, optimizer=optimizer,
                         learning_rate=1e-3 if optimizer == "adam" else 3e-3)
    agent = DCoachAgent((32, 32, 3), 2, config, seed=0)
    teach(agent, steps=600)
    assert agent.encoder_frozen, agent.ae_error
    frozen_weights = encoder_weights(agent)
    noise = np.random.default_rng(1).integers(0, 256, size=(len(agent.buffer), 32, 32, 3), dtype=np.uint8)
    agent.buffer.images[:len(agent.buffer)] = noise
    updates = 0
    while agent.encoder_frozen and updates < 20:
        agent._batch_update()
        updates += 1
    assert not agent.encoder_frozen and updates <= 3, (updates, agent.ae_error)
    assert all(torch.equal(a, b) for a, b in zip(frozen_weights, encoder_weights(agent)))  # frozen till then
    agent._batch_update()  # unfrozen: the autoencoder trains again
    assert any(not torch.equal(a, b) for a, b in zip(frozen_weights, encoder_weights(agent)))


def test_the_reference_check_interval_decides_only_every_n_steps():
    agent = DCoachAgent((32, 32, 3), 2, AgentConfig(variant="A", ae_threshold=1.0, ae_window=5,
                                                    ae_check_interval=40), seed=0)
    teach(agent, steps=79)
    assert len(agent.ae_errors) == 5 and agent.encoder_frozen  # decided at step 40
    agent.config = AgentConfig(variant="A", ae_threshold=1e-9, ae_window=5, ae_check_interval=40)
    teach(agent, steps=0)
    assert agent.encoder_frozen  # no new decision before step 80 ...
    teach(agent, steps=1)
    assert not agent.encoder_frozen  # ... and at step 80 the error is above the (new) epsilon


def test_the_reference_optimiser_learns_and_keeps_its_state_across_a_save():
    config = AgentConfig(variant="B", optimizer="reference", learning_rate=3e-3, learning_rate_half_life=0.0)
    agent = DCoachAgent((32, 32, 3), 2, config, seed=0)
    assert isinstance(agent.optimizer, torch.optim.SGD) and isinstance(agent.ae_optimizer, torch.optim.Adam)
    teach(agent, steps=300)
    copy = DCoachAgent((32, 32, 3), 2, config, seed=5)
    copy.load_state_dict(agent.state_dict())
    assert copy.ae_optimizer.state_dict()["state"].keys() == agent.ae_optimizer.state_dict()["state"].keys()
    with pytest.raises(ConfigError, match="unknown optimizer 'sgd'; allowed: adam, reference"):
        AgentConfig(optimizer="sgd")


def test_variant_c_trains_no_autoencoder():
    agent = DCoachAgent((32, 32, 3), 2, AgentConfig(variant="C"), seed=0)
    decoder_before = [p.detach().clone() for p in agent.network.decoder.parameters()]
    teach(agent, steps=200)
    assert np.isnan(agent.ae_error)
    assert all(torch.equal(a, b) for a, b in zip(decoder_before, agent.network.decoder.parameters()))


def test_label_is_the_action_moved_by_e_times_h_and_clipped():
    agent = DCoachAgent((32, 32, 3), 2, AgentConfig(error_magnitude=0.3), seed=0)
    observation = SquareEnv().reset(seed=0)[0]
    stats = agent.learn(observation, np.array([0.1, 0.9], dtype=np.float32), np.array([1, 1], dtype=np.int8))
    assert stats.corrected
    np.testing.assert_allclose(stats.label, [0.4, 1.0], atol=1e-6)
    assert len(agent.buffer) == 1
    assert not agent.learn(observation, np.zeros(2, np.float32), np.zeros(2, np.int8)).corrected
    assert len(agent.buffer) == 1


def test_a_label_margin_keeps_labels_inside_the_bounds_a_tanh_head_reaches_only_at_infinity():
    agent = DCoachAgent((32, 32, 3), 2, AgentConfig(error_magnitude=0.3, label_margin=0.1), seed=0)
    label = agent.label(np.array([0.95, -0.5], dtype=np.float32), np.array([1, -1], dtype=np.int8))
    np.testing.assert_allclose(label, [0.9, -0.8], atol=1e-6)  # the bound 1 moved in by 10% of the half-range
    assert label.dtype == np.float32
    with pytest.raises(ConfigError, match="label_margin must be a fraction"):
        AgentConfig(label_margin=1.0)


def test_same_seed_same_learning():
    runs = [teach(DCoachAgent((32, 32, 3), 2, AgentConfig(), seed=3), steps=150, seed=1) for _ in range(2)]
    assert runs[0] == runs[1]


def test_state_dict_continues_exactly():
    reference = DCoachAgent((32, 32, 3), 2, AgentConfig(), seed=0)
    teach(reference, steps=120)
    copy = DCoachAgent((32, 32, 3), 2, AgentConfig(), seed=99)
    copy.load_state_dict(reference.state_dict())
    assert teach(reference, steps=60, seed=5) == teach(copy, steps=60, seed=5)


def test_network_size_follows_the_observation_shape():
    assert DCoachAgent((64, 64, 3), 2).network.latent_size == 8 * 8 * 4
    assert DCoachAgent((32, 48, 1), 3).network.latent_size == 4 * 6 * 4
    with pytest.raises(ConfigError, match="divisible by 8"):
        DCoachAgent((30, 30, 3), 2)


def test_unknown_variant_is_refused_with_the_allowed_ones():
    with pytest.raises(ConfigError, match="A, B, C"):
        AgentConfig(variant="D")


def test_learning_rate_halves_every_half_life_down_to_the_floor():
    config = AgentConfig(learning_rate=1e-3, learning_rate_hold=0, learning_rate_half_life=100, learning_rate_floor=2e-4)
    assert config.learning_rate_at(0) == pytest.approx(1e-3)
    assert config.learning_rate_at(100) == pytest.approx(5e-4)
    assert config.learning_rate_at(10_000) == pytest.approx(2e-4)
    assert AgentConfig(learning_rate_half_life=0).learning_rate_at(10_000) == AgentConfig().learning_rate
    held = AgentConfig(learning_rate=1e-3, learning_rate_hold=300, learning_rate_half_life=100, learning_rate_floor=2e-4)
    assert held.learning_rate_at(300) == pytest.approx(1e-3)
    assert held.learning_rate_at(400) == pytest.approx(5e-4)
    with pytest.raises(ConfigError, match="learning_rate_hold"):
        AgentConfig(learning_rate_hold=-1)
    stored = AgentConfig().to_dict()
    del stored["learning_rate_hold"]  # a session saved before the hold existed decayed from step 0
    assert AgentConfig.from_dict(stored).learning_rate_hold == 0.0
    agent = DCoachAgent((32, 32, 3), 2, config, seed=0)
    teach(agent, steps=150)
    assert agent.optimizer.param_groups[0]["lr"] == pytest.approx(config.learning_rate_at(agent.step - 1), rel=0.02)
