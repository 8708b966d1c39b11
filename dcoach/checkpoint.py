"""Policy checkpoints: a trained policy with what it was made for, saved and loaded exactly.

A checkpoint records its kind: "dcoach-network" (a `DCoachNetwork`, for images or states) or
"coach-rbf" (COACH's `RBFPolicy`). Checkpoints written before kinds existed are networks.
"""

from __future__ import annotations

import io
import os
import pickle
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np
import torch

from dcoach.atomic_files import write_atomically
from dcoach.config_io import config_from_dict, config_to_dict
from dcoach.errors import CheckpointError, ConfigError, DCoachError
from dcoach.coach import RBFPolicy
from dcoach.networks import DCoachNetwork, NetworkConfig

POLICY_FORMAT = "dcoach-policy"
POLICY_VERSION = 1
NETWORK_KIND = "dcoach-network"
RBF_KIND = "coach-rbf"
POLICY_KINDS = (NETWORK_KIND, RBF_KIND)

Policy = DCoachNetwork | RBFPolicy
"""A loaded policy: `act(observation) -> action`, with `obs_shape` and `action_size`."""


def verify_archive(path: Path, kind: str = "a PyTorch file") -> str | None:
    """Why the zip archive at `path` (what torch.save and numpy.savez write; `kind` names which) is
    not whole, or None if every member's CRC-32 matches its bytes (torch.load does not check them)."""
    try:
        if not zipfile.is_zipfile(path):
            return f"it is truncated or not {kind}"
        with zipfile.ZipFile(path) as archive:
            damaged = archive.testzip()
    except (OSError, EOFError, ValueError, zipfile.BadZipFile, zlib.error, NotImplementedError) as reason:
        return f"it is damaged ({reason})"
    if damaged is not None:
        return f"it is damaged (the checksum of its part {damaged} does not match its contents)"
    return None


def read_torch_file(path: Path, error: type[DCoachError], what: str) -> Any:
    """torch.load of a file of tensors and plain values (no pickled code), its archive's checksums
    checked first; a file that cannot be read so raises `error` with `what` and a short reason
    (PyTorch's own message would advise loading it with weights_only=False, which is wrong for a
    file that is not ours)."""
    damage = verify_archive(path)
    if damage is not None:
        raise error(f"{what}: {damage}")
    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    # KeyError, IndexError: what torch's unpickler raises for some byte strings that are no pickle
    except (RuntimeError, EOFError, pickle.UnpicklingError, zipfile.BadZipFile, ValueError, KeyError, IndexError,
            TypeError, AttributeError) as reason:
        if isinstance(reason, EOFError) or "failed finding central directory" in str(reason):
            cause = "it is truncated or not a PyTorch file"
        elif isinstance(reason, pickle.UnpicklingError):
            cause = "it holds objects other than tensors and plain values"
        else:
            cause = "it is not a PyTorch file this testbed wrote"
        raise error(f"{what}: {cause}") from None


def policy_payload(network: Policy, task: str, metadata: dict[str, Any] | None = None) -> dict[str, Any]:
    """What a checkpoint of the policy `network` holds (tensors and plain values): its kind, the
    task it was taught on, its shapes, configuration and weights (a copy, not the live tensors)."""
    payload: dict[str, Any] = {
        "format": POLICY_FORMAT,
        "version": POLICY_VERSION,
        "task": task,
        "obs_shape": list(network.obs_shape),
        "action_size": network.action_size,
        "metadata": metadata or {},
    }
    if isinstance(network, RBFPolicy):
        payload["kind"] = RBF_KIND
        payload["rbf"] = {name: torch.from_numpy(value) if isinstance(value, np.ndarray) else value
                          for name, value in network.to_payload().items()}
    else:
        payload["kind"] = NETWORK_KIND
        payload["network_config"] = config_to_dict(network.config)
        payload["state_dict"] = {name: tensor.detach().clone() for name, tensor in network.state_dict().items()}
        if network.bounded:  # a checkpoint without them acts in [-1, 1]
            payload["action_low"], payload["action_high"] = network.action_low.tolist(), network.action_high.tolist()
    return payload


def save_policy(path: str | os.PathLike, network: Policy, task: str,
                metadata: dict[str, Any] | None = None) -> None:
    """Write the policy `network` (a DCoachNetwork or COACH's RBFPolicy) to `path` atomically,
    tagged with its kind and the task it was taught on."""
    data = torch_bytes(policy_payload(network, task, metadata))
    write_atomically(Path(path), lambda stream: stream.write(data), binary=True)


def torch_bytes(payload: Any) -> bytes:
    """`payload` as torch.save writes it (serialised in memory, so that a failed file write raises
    the OSError that says why, where torch.save to a file would raise an obscure RuntimeError)."""
    stream = io.BytesIO()
    torch.save(payload, stream)
    return stream.getvalue()


def load_policy(path: str | os.PathLike, task: str | None = None) -> tuple[Policy, dict[str, Any]]:
    """Load a policy saved by `save_policy`; with `task`, refuse one made for another task.

    Returns the policy (a DCoachNetwork in eval mode, or an RBFPolicy) and the checkpoint's
    metadata, with its kind.
    """
    path = Path(path)
    if path.is_dir():  # a session's folder, most likely: its checkpoint is the policy.pt in it
        raise CheckpointError(f"policy checkpoint {path} is a folder, not a file: give the checkpoint in it, "
                              f"{path / 'policy.pt'}")
    if not path.is_file():
        raise CheckpointError(f"policy checkpoint {path} does not exist")
    payload = read_torch_file(path, CheckpointError,
                              f"policy checkpoint {path} is corrupt or not a checkpoint (a checkpoint is the "
                              f"policy.pt that a teaching session writes with --out or --session, or save_policy)")
    return policy_from_payload(payload, str(path), task)


def policy_from_payload(payload: Any, source: str, task: str | None = None) -> tuple[Policy, dict[str, Any]]:
    """The policy a checkpoint's payload (`policy_payload`) holds, and its metadata with its kind;
    with `task`, refuse one made for another task. `source` names where it came from in errors."""
    if not isinstance(payload, dict) or payload.get("format") != POLICY_FORMAT:
        raise CheckpointError(f"{source} is not a D-COACH policy checkpoint")
    if payload.get("version") != POLICY_VERSION:
        raise CheckpointError(f"{source} has checkpoint version {payload.get('version')}; "
                              f"this testbed reads version {POLICY_VERSION}")
    if task is not None and payload["task"] != task:
        raise CheckpointError(f"{source} holds a policy for task {payload['task']!r}, not {task!r}")
    kind = payload.get("kind", NETWORK_KIND)
    if kind not in POLICY_KINDS:
        raise CheckpointError(f"{source} holds a policy of kind {kind!r}; this testbed loads {', '.join(POLICY_KINDS)}")
    metadata = {"task": payload["task"], "kind": kind, **payload["metadata"]}
    if kind == RBF_KIND:
        rbf = {name: value.numpy() if isinstance(value, torch.Tensor) else value
               for name, value in payload["rbf"].items()}
        return RBFPolicy.from_payload(rbf), metadata
    # a setting an older policy lacks takes what policies had then (NetworkConfig.LEGACY_DEFAULTS)
    try:
        config = config_from_dict(NetworkConfig, payload["network_config"])
    except ConfigError as error:
        raise CheckpointError(f"{source} was written by another version of the testbed: {error}") from None
    network = DCoachNetwork(tuple(payload["obs_shape"]), payload["action_size"], config,
                            payload.get("action_low"), payload.get("action_high"))
    network.load_state_dict(payload["state_dict"])
    network.eval()
    return network, metadata
