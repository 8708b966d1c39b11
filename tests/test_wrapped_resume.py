"""Exact resume and replay once the corrections buffer has filled and wrapped, for every variant.

Each case teaches a small buffer (K = 20) past its capacity, stops, resumes to the end and
compares with the same session run without a stop: the policy, the costs and the corrections log
must be bit-equal; then the resumed session's log is replayed into a fresh agent, which must
rebuild its policy bit-equal too.
"""

import numpy as np
import pytest
import torch

import dcoach.agent
from dcoach import load_policy
from dcoach.errors import SessionError
from dcoach.session import SessionStore
from tasks.replay import replay_session
from tasks.teach import run_teaching_command

FAST = ["--teacher", "sim", "--torch-threads", "1", "--quiet"]
CAPACITY = 20
SMALL = ["--buffer-capacity", str(CAPACITY), "--buffer-min-size", "8", "--episode-seconds", "3"]
"""A small buffer, and 30-step episodes (so that the stop falls mid-episode, the whole session
crosses episode ends, and replay's held-out episodes are short)."""
WHOLE, PART = "0.12", "0.07"
"""Teacher minutes of the whole session (72 steps) and of its first run (42 steps: the buffer has
wrapped by then in every case)."""

CASES = {
    "A": ["--variant", "A"],
    "B": ["--variant", "B"],
    "C": ["--variant", "C"],
    "basic": ["--variant", "basic", "--demonstration-minutes", "0.01", "--pretrain-window", "5",
              "--pretrain-max-updates", "20", "--pretrain-batch-size", "8"],
    "coach": ["--variant", "coach", "--obs", "state"],
    "hg-dagger": ["--variant", "hg-dagger", "--teacher-delay", "0.3", "--learning-rate", "5e-4"],
    "credit": ["--variant", "A", "--credit-window", "0.65", "--credit-start", "0.25"],
}


def teach(*args: str):
    return run_teaching_command("reacher", [*FAST, *args])


def policy_tensors(path) -> list[torch.Tensor]:
    policy, metadata = load_policy(path)
    if metadata["kind"] == "coach-rbf":
        return [torch.from_numpy(policy.weights)]
    return list(policy.state_dict().values())


def assert_same_policy(a, b) -> None:
    first, second = policy_tensors(a), policy_tensors(b)
    assert len(first) == len(second)
    assert all(torch.equal(x, y) for x, y in zip(first, second))


@pytest.mark.parametrize("case", list(CASES))
def test_a_session_resumed_after_its_buffer_wrapped_ends_exactly_and_replays_exactly(case, tmp_path, monkeypatch):
    # hg-dagger keeps every label in a buffer of at least DATASET_CAPACITY: shrink that so it wraps here too.
    monkeypatch.setattr(dcoach.agent, "DATASET_CAPACITY", 0)
    options = [*CASES[case], *SMALL]
    whole, part = tmp_path / "whole", tmp_path / "part"
    teach(*options, "--minutes", WHOLE, "--session", str(whole))
    teach(*options, "--minutes", PART, "--session", str(part))
    appended = len(SessionStore.open(part)[0].corrections()["step"])  # each logged row went to the buffer
    assert appended > CAPACITY and appended % CAPACITY, "the buffer had not wrapped at the stop"
    summary = teach("--minutes", WHOLE, "--resume", str(part))
    assert summary.steps == 72

    assert (part / "costs.csv").read_text() == (whole / "costs.csv").read_text()
    assert_same_policy(part / "policy.pt", whole / "policy.pt")
    resumed_log, whole_log = SessionStore.open(part)[0].corrections(), SessionStore.open(whole)[0].corrections()
    assert sorted(resumed_log) == sorted(whole_log)
    for name in whole_log:
        np.testing.assert_array_equal(resumed_log[name], whole_log[name], err_msg=name)
    policy, metadata = load_policy(part / "policy.pt")
    if metadata["kind"] != "coach-rbf":
        # A head saturated at the bounds ([-1, 1] here) has zero gradients: which pairs were drawn
        # after the resume would then not show in the weights.
        actions = np.stack([policy.act(observation) for observation in resumed_log["image"]])
        assert np.any(np.abs(actions) < 0.99), "the policy saturated"

    if case == "basic":  # its autoencoder was pre-trained on a demonstration the log does not keep
        with pytest.raises(SessionError, match="pre-trained on a demonstration"):
            replay_session(part, out=tmp_path / "replay", episodes=1)
        return
    replayed = replay_session(part, out=tmp_path / "replay", episodes=1)
    assert replayed["corrections"] == summary.corrections
    assert_same_policy(tmp_path / "replay" / "policy.pt", part / "policy.pt")
    assert replayed["mean_cost"] == replayed["session_mean_cost"]
