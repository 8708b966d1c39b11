"""The encoder options: random-shift augmentation of the batch images (DrQ) and the spatial-softmax
keypoint head (Levine et al. 2016), on their own, in the agent, in a session and in a checkpoint."""

import json

import numpy as np
import pytest
import torch

from dcoach import AgentConfig, ConfigError, DCoachAgent, load_policy, save_policy
from dcoach.augmentation import random_shift
from dcoach.networks import DCoachNetwork, NetworkConfig, SpatialSoftmax
from fake_env import teach
from tasks.teach import run_teaching_command

KEYPOINTS = NetworkConfig(encoder_output="keypoints")


def square_images(count: int, size: int = 32) -> np.ndarray:
    """(count, size, size, 3) uint8: grey with one white pixel at (10 + i, 12) in image i."""
    images = np.full((count, size, size, 3), 60, dtype=np.uint8)
    for index in range(count):
        images[index, 10 + index, 12] = 255
    return images


def test_the_shift_keeps_the_shape_moves_content_at_most_pad_pixels_and_differs_per_image():
    images = square_images(8)
    shifted = random_shift(images, 4, np.random.default_rng(3))
    assert shifted.shape == images.shape and shifted.dtype == np.uint8
    moves = []
    for index in range(len(images)):
        rows, cols = np.nonzero(shifted[index, :, :, 0] == 255)
        assert len(rows) == 1, "the white pixel left the image or was repeated"
        moves.append((rows[0] - (10 + index), cols[0] - 12))
    assert all(abs(row) <= 4 and abs(col) <= 4 for row, col in moves), moves
    assert len(set(moves)) > 1, "every image moved alike"
    np.testing.assert_array_equal(shifted, random_shift(images, 4, np.random.default_rng(3)))
    assert not np.array_equal(shifted, random_shift(images, 4, np.random.default_rng(4)))


def test_the_border_is_repeated_into_the_space_the_shift_uncovers():
    image = np.zeros((1, 8, 8, 1), dtype=np.uint8)
    image[0, :, 0] = 200  # the left column
    for seed in range(20):
        shifted = random_shift(image, 2, np.random.default_rng(seed))
        assert set(np.unique(shifted)) <= {0, 200}
        assert np.all(shifted[0, :, 0] == 200) or np.all(shifted[0, :, 0] == 0)


def test_no_shift_returns_the_images_and_draws_nothing():
    images = square_images(4)
    rng = np.random.default_rng(0)
    state = json.dumps(rng.bit_generator.state)
    assert random_shift(images, 0, rng) is images
    assert json.dumps(rng.bit_generator.state) == state
    agent = DCoachAgent((32, 32, 3), 2, AgentConfig(), seed=0)
    assert agent.augment(images) is images
    with pytest.raises(ConfigError, match="pixels >= 0"):
        random_shift(images, -1, rng)


def test_batch_updates_train_on_shifted_images_and_draw_the_same_pairs():
    plain = DCoachAgent((32, 32, 3), 2, AgentConfig(variant="B"), seed=5)
    shifted = DCoachAgent((32, 32, 3), 2, AgentConfig(variant="B", random_shift=4), seed=5)
    teach(plain, steps=60)
    teach(shifted, steps=60)
    # a separate stream: the buffer's generator has drawn the same pairs in both
    assert plain.rng.bit_generator.state == shifted.rng.bit_generator.state
    assert plain.updates == shifted.updates
    assert any(not torch.equal(a, b) for a, b in zip(plain.network.parameters(), shifted.network.parameters()))


def test_the_policy_cost_sees_the_shifted_images_and_the_autoencoder_the_stored_ones():
    agent = DCoachAgent((32, 32, 3), 2, AgentConfig(variant="B", random_shift=4), seed=1)
    teach(agent, steps=30)
    images, labels = agent.buffer.sample(8, agent.rng)
    shifted = agent.augment(images)
    assert not np.array_equal(shifted, images)

    def reconstruction_error(batch: np.ndarray) -> float:
        with torch.no_grad():
            x = torch.from_numpy(batch).permute(0, 3, 1, 2).float() / 255
            return float(torch.nn.functional.mse_loss(agent.network.reconstruct(x), x))

    stored, moved = reconstruction_error(images), reconstruction_error(shifted)
    assert stored != moved
    agent._update(images, labels, with_autoencoder=True, policy_images=shifted)
    assert agent.ae_errors[-1] == pytest.approx(stored, rel=1e-5)


def test_a_shifting_agent_continues_exactly_after_a_save():
    config = AgentConfig(variant="B", random_shift=4)
    agent = DCoachAgent((32, 32, 3), 2, config, seed=2)
    teach(agent, steps=40)
    copy = DCoachAgent((32, 32, 3), 2, config, seed=99)
    copy.load_state_dict(agent.state_dict())
    teach(agent, steps=30, seed=1)
    teach(copy, steps=30, seed=1)
    assert all(torch.equal(a, b) for a, b in zip(agent.network.parameters(), copy.network.parameters()))


def test_options_that_need_images_are_refused_on_states():
    with pytest.raises(ConfigError, match="random_shift 4 shifts images"):
        DCoachAgent((4,), 2, AgentConfig(variant="C", random_shift=4))
    with pytest.raises(ConfigError, match="encoder_output keypoints .* state observations"):
        DCoachNetwork((4,), 2, KEYPOINTS)
    with pytest.raises(ConfigError, match="allowed: flatten, keypoints"):
        NetworkConfig(encoder_output="pooled")
    with pytest.raises(ConfigError, match="keypoint_maps 32 .* needs encoder_output keypoints, not flatten"):
        NetworkConfig(keypoint_maps=32)


def test_spatial_softmax_gives_the_position_of_a_single_peak():
    features = torch.zeros(1, 2, 8, 8)
    features[0, 0, 2, 5] = 50.0  # map 0: row 2, column 5
    features[0, 1, 7, 0] = 50.0  # map 1: the bottom left corner
    keypoints = SpatialSoftmax(2, 8, 8)(features)[0]
    step = 2.0 / 7  # between neighbouring pixel centres in [-1, 1]
    expected = torch.tensor([-1 + 5 * step, -1 + 2 * step, -1.0, 1.0])
    torch.testing.assert_close(keypoints, expected, atol=1e-4, rtol=0)
    flat = SpatialSoftmax(2, 8, 8)(torch.zeros(1, 2, 8, 8))[0]  # no peak: the centre
    torch.testing.assert_close(flat, torch.zeros(4), atol=1e-6, rtol=0)


def test_the_keypoint_head_reads_two_values_a_map_and_the_decoder_the_latent():
    flat = DCoachNetwork((64, 64, 3), 2)
    own = DCoachNetwork((64, 64, 3), 2, KEYPOINTS)
    projected = DCoachNetwork((64, 64, 3), 2, NetworkConfig(encoder_output="keypoints", keypoint_maps=32))
    assert flat.head.layers[0].in_features == 256
    assert own.head.layers[0].in_features == 2 * 4 and projected.head.layers[0].in_features == 2 * 32
    assert own.latent_size == flat.latent_size == 256
    x = torch.rand(3, 3, 64, 64)
    assert own.reconstruct(x).shape == x.shape and own.policy(x).shape == (3, 2)


def test_a_frozen_encoder_still_lets_the_keypoint_readout_learn():
    agent = DCoachAgent((32, 32, 3), 2, AgentConfig(variant="A", network=KEYPOINTS), seed=0)
    teach(agent, steps=40)
    images, labels = agent.buffer.sample(8, agent.rng)
    agent.encoder_frozen = True
    encoder = [p.detach().clone() for p in agent.network.encoder.parameters()]
    readout = [p.detach().clone() for p in agent.network.readout.parameters()]
    agent._update(images, labels, with_autoencoder=True)
    assert all(torch.equal(a, b) for a, b in zip(encoder, agent.network.encoder.parameters()))
    assert any(not torch.equal(a, b) for a, b in zip(readout, agent.network.readout.parameters()))


@pytest.mark.parametrize("network", [KEYPOINTS, NetworkConfig(encoder_output="keypoints", keypoint_maps=6)])
def test_a_keypoint_policy_loads_with_its_own_head(tmp_path, network):
    agent = DCoachAgent((64, 64, 3), 2, AgentConfig(network=network), seed=3)
    save_policy(tmp_path / "policy.pt", agent.network, "reacher")
    loaded, _ = load_policy(tmp_path / "policy.pt")
    assert loaded.config == network
    assert isinstance(loaded.readout, SpatialSoftmax)
    image = np.random.default_rng(0).integers(0, 256, (64, 64, 3), dtype=np.uint8)
    np.testing.assert_array_equal(agent.act(image), loaded.act(image))


def test_a_checkpoint_without_the_head_setting_loads_flattened(tmp_path):
    agent = DCoachAgent((64, 64, 3), 2, AgentConfig(), seed=3)
    save_policy(tmp_path / "policy.pt", agent.network, "reacher")
    payload = torch.load(tmp_path / "policy.pt", weights_only=True)
    for name in ("encoder_output", "keypoint_maps"):
        del payload["network_config"][name]
    torch.save(payload, tmp_path / "old.pt")
    old, _ = load_policy(tmp_path / "old.pt")
    assert old.config.encoder_output == "flatten" and old.head.layers[0].in_features == 256
    stored = AgentConfig().to_dict()
    del stored["random_shift"]
    assert AgentConfig.from_dict(stored).random_shift == 0


@pytest.mark.parametrize("options", [["--random-shift", "4"], ["--encoder-output", "keypoints"]])
def test_a_short_reacher_session_teaches_with_each_option(tmp_path, options):
    summary = run_teaching_command("reacher", ["--teacher", "sim", "--torch-threads", "1", "--quiet",
                                               "--minutes", "0.1", "--out", str(tmp_path), *options])
    assert summary.steps == 60 and summary.corrections > 0
    agent_config = json.loads((tmp_path / "summary.json").read_text())["agent_config"]
    if options[0] == "--random-shift":
        assert agent_config["random_shift"] == 4
    else:
        assert agent_config["network"]["encoder_output"] == "keypoints"
        policy, _ = load_policy(tmp_path / "policy.pt", task="reacher")
        assert isinstance(policy.readout, SpatialSoftmax)
