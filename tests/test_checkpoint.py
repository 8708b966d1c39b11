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


def test_encoder_slope_round_trips_and_old_checkpoints_load_as_relu(tmp_path):
    from dcoach.networks import NetworkConfig
    for slope in (0.0, 0.1):
        config = AgentConfig(network=NetworkConfig(negative_slope=slope))
        agent = DCoachAgent((64, 64, 3), 2, config, seed=1)
        save_policy(tmp_path / "policy.pt", agent.network, "reacher")
        network, _ = load_policy(tmp_path / "policy.pt")
        assert network.config.negative_slope == slope
        image = np.random.default_rng(1).integers(0, 256, (64, 64, 3), dtype=np.uint8)
        np.testing.assert_array_equal(agent.act(image), network.act(image))
    payload = torch.load(tmp_path / "policy.pt", weights_only=True)
    del payload["network_config"]["negative_slope"]  # as written before the slope was saved
    torch.save(payload, tmp_path / "old.pt")
    assert load_policy(tmp_path / "old.pt")[0].config.negative_slope == 0.0
    assert AgentConfig.from_dict(config.to_dict()) == config


def test_missing_corrupt_and_foreign_checkpoints_are_refused(tmp_path):
    with pytest.raises(CheckpointError, match="does not exist"):
        load_policy(tmp_path / "none.pt")
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="corrupt"):
        load_policy(tmp_path / "junk.pt")
    agent = DCoachAgent((64, 64, 3), 2, AgentConfig(), seed=0)
    save_policy(tmp_path / "policy.pt", agent.network, "pusher")
    with pytest.raises(CheckpointError, match="'pusher', not 'reacher'"):
        load_policy(tmp_path / "policy.pt", task="reacher")
