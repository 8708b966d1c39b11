import numpy as np
import pytest
import torch

from dcoach import AgentConfig, CheckpointError, DCoachAgent, load_policy, save_policy


def test_policy_round_trips_exactly(tmp_path):
    agent = DCoachAgent((64, 64, 3), 2, AgentConfig(), seed=4)
    save_policy(tmp_path / "policy.pt", agent.network, "reacher", metadata={"variant": "A"})
    network, metadata = load_policy(tmp_path / "policy.pt", task="reacher")
    assert metadata == {"task": "reacher", "kind": "dcoach-network", "variant": "A"}
    for (name, a), (_, b) in zip(agent.network.state_dict().items(), network.state_dict().items()):
        assert torch.equal(a, b), name
    image = np.random.default_rng(0).integers(0, 256, (64, 64, 3), dtype=np.uint8)
    np.testing.assert_array_equal(agent.act(image), network.act(image))


def test_encoder_settings_round_trip_and_old_checkpoints_load_as_made(tmp_path):
    from dcoach.networks import NetworkConfig
    image = np.random.default_rng(1).integers(0, 256, (64, 64, 3), dtype=np.uint8)
    for slope, centred in ((0.0, False), (0.1, True), (0.1, False)):
        config = AgentConfig(network=NetworkConfig(negative_slope=slope, centred_input=centred))
        agent = DCoachAgent((64, 64, 3), 2, config, seed=1)
        save_policy(tmp_path / "policy.pt", agent.network, "reacher")
        network, _ = load_policy(tmp_path / "policy.pt")
        assert (network.config.negative_slope, network.config.centred_input) == (slope, centred)
        np.testing.assert_array_equal(agent.act(image), network.act(image))
        assert AgentConfig.from_dict(config.to_dict()) == config
    # written before the slope and the centring were saved: plain ReLUs on [0, 1] pixels
    payload = torch.load(tmp_path / "policy.pt", weights_only=True)
    for name in ("negative_slope", "centred_input"):
        del payload["network_config"][name]
    torch.save(payload, tmp_path / "old.pt")
    old, _ = load_policy(tmp_path / "old.pt")
    assert (old.config.negative_slope, old.config.centred_input) == (0.0, False)
    # a session folder's agent settings from before the centring resume with [0, 1] pixels too
    stored = AgentConfig().to_dict()
    del stored["network"]["centred_input"]
    assert AgentConfig.from_dict(stored).network.centred_input is False
    payload["network_config"]["dropout"] = 0.5  # a setting this version does not know
    torch.save(payload, tmp_path / "newer.pt")
    with pytest.raises(CheckpointError, match="another version.*dropout"):
        load_policy(tmp_path / "newer.pt")


def test_a_centred_encoder_sees_pixels_in_minus_one_to_one():
    from dcoach.networks import Encoder
    centred, plain = Encoder(3, (4,), centred=True), Encoder(3, (4,), centred=False)
    plain.load_state_dict(centred.state_dict())
    x = torch.rand(2, 3, 8, 8)
    torch.testing.assert_close(centred(x), plain(2 * x - 1))
    assert not torch.allclose(centred(x), plain(x))


def test_missing_corrupt_and_foreign_checkpoints_are_refused(tmp_path):
    with pytest.raises(CheckpointError, match="does not exist"):
        load_policy(tmp_path / "none.pt")
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="corrupt") as refused:
        load_policy(tmp_path / "junk.pt")
    message = str(refused.value)
    assert "junk.pt" in message and "policy.pt that a teaching session writes" in message
    assert "weights_only" not in message and "issue" not in message  # not PyTorch's advice
    saved = tmp_path / "cut.pt"
    save_policy(saved, DCoachAgent((64, 64, 3), 2, AgentConfig(), seed=0).network, "reacher")
    saved.write_bytes(saved.read_bytes()[:1000])  # a copy cut short
    with pytest.raises(CheckpointError, match="truncated or not a PyTorch file"):
        load_policy(saved)
    agent = DCoachAgent((64, 64, 3), 2, AgentConfig(), seed=0)
    save_policy(tmp_path / "policy.pt", agent.network, "pusher")
    with pytest.raises(CheckpointError, match="'pusher', not 'reacher'"):
        load_policy(tmp_path / "policy.pt", task="reacher")
