"""Policy checkpoints: a trained network with what it was made for, saved and loaded exactly."""

from __future__ import annotations

import os
import pickle
import zipfile
from pathlib import Path
from typing import Any

import torch

from dcoach.atomic_files import write_atomically
from dcoach.errors import CheckpointError
from dcoach.networks import DCoachNetwork, NetworkConfig

POLICY_FORMAT = "dcoach-policy"
POLICY_VERSION = 1


def save_policy(path: str | os.PathLike, network: DCoachNetwork, task: str,
                metadata: dict[str, Any] | None = None) -> None:
    """Write `network` to `path` atomically, tagged with the task it was taught on."""
    path = Path(path)
    payload = {
        "format": POLICY_FORMAT,
        "version": POLICY_VERSION,
        "task": task,
        "obs_shape": list(network.obs_shape),
        "action_size": network.action_size,
        "network_config": {"conv_filters": list(network.config.conv_filters),
                           "hidden_units": list(network.config.hidden_units),
                           "negative_slope": network.config.negative_slope},
        "state_dict": network.state_dict(),
        "metadata": metadata or {},
    }
    write_atomically(path, lambda stream: torch.save(payload, stream), binary=True)


def load_policy(path: str | os.PathLike, task: str | None = None) -> tuple[DCoachNetwork, dict[str, Any]]:
    """Load a policy saved by `save_policy`; with `task`, refuse one made for another task.

    Returns the network (in eval mode) and the checkpoint's metadata.
    """
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"policy checkpoint {path} does not exist")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except (RuntimeError, EOFError, pickle.UnpicklingError, zipfile.BadZipFile, ValueError) as error:
        raise CheckpointError(f"policy checkpoint {path} is corrupt or not a checkpoint: {error}") from error
    if not isinstance(payload, dict) or payload.get("format") != POLICY_FORMAT:
        raise CheckpointError(f"{path} is not a D-COACH policy checkpoint")
    if payload.get("version") != POLICY_VERSION:
        raise CheckpointError(f"{path} has checkpoint version {payload.get('version')}; "
                              f"this testbed reads version {POLICY_VERSION}")
    if task is not None and payload["task"] != task:
        raise CheckpointError(f"{path} holds a policy for task {payload['task']!r}, not {task!r}")
    config = NetworkConfig(conv_filters=tuple(payload["network_config"]["conv_filters"]),
                           hidden_units=tuple(payload["network_config"]["hidden_units"]),
                           # policies saved before the leaky encoder had plain ReLUs
                           negative_slope=float(payload["network_config"].get("negative_slope", 0.0)))
    network = DCoachNetwork(tuple(payload["obs_shape"]), payload["action_size"], config)
    network.load_state_dict(payload["state_dict"])
    network.eval()
    return network, {"task": payload["task"], **payload["metadata"]}
