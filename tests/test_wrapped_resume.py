"""Exact resume and replay once the corrections buffer has filled and wrapped, for every variant.

Each case teaches a small buffer (K = 20) past its capacity, stops, resumes to the end and
compares with the same session run without a stop: the policy, the costs and the corrections log
must be bit-equal; then the resumed session's log is replayed into a fresh agent, which must
rebuild its policy bit-equal too (basic's after pre-training its autoencoder on the demonstration
the session folder keeps).
"""

import shutil
from pathlib import Path

import numpy as np
import pytest
import torch

import dcoach.agent
from dcoach import load_policy
from dcoach.checkpoint import read_torch_file, torch_bytes
from dcoach.errors import SessionError
from dcoach.session import SessionStore
from dcoach.session.store import DEMONSTRATION_FILE, STATE_FILE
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
    "bd-coach": ["--variant", "bd-coach"],
    "clic": ["--variant", "clic", "--learning-rate", "5e-4"],  # an update every step saturates it here at 2.5e-3
    "credit": ["--variant", "A", "--credit-window", "0.65", "--credit-start", "0.25"],
    "unshifted": ["--variant", "A", "--random-shift", "0", "--replay-interval", "5"],  # the default before the reacher's
    "keypoints": ["--variant", "B", "--encoder-output", "keypoints", "--keypoint-maps", "8"],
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

    if case == "basic":  # pre-trained on the demonstration its folder keeps, written once by the first run
        assert (part / DEMONSTRATION_FILE).read_bytes() == (whole / DEMONSTRATION_FILE).read_bytes()
    replayed = replay_session(part, out=tmp_path / "replay", episodes=1)
    assert replayed["corrections"] == summary.corrections
    assert_same_policy(tmp_path / "replay" / "policy.pt", part / "policy.pt")
    assert replayed["mean_cost"] == replayed["session_mean_cost"]


BASIC = [*CASES["basic"], *SMALL]


# One worker runs this module (pytest -n 2 --dist loadgroup): the module fixture below is made once.
pytestmark = pytest.mark.xdist_group("test_wrapped_resume")


@pytest.fixture(scope="module")
def basic_session(tmp_path_factory):
    """A basic session folder, saved after its pre-training."""
    directory = tmp_path_factory.mktemp("basic") / "session"
    teach(*BASIC, "--minutes", PART, "--session", str(directory))
    return directory


def test_a_basic_session_replays_into_a_label_variant_but_no_other_session_into_basic(basic_session, tmp_path):
    replayed = replay_session(basic_session, variant="C", out=tmp_path / "C", episodes=1)
    assert replayed["variant"] == "C" and replayed["corrections"] > 0
    other = tmp_path / "A"
    teach("--variant", "A", *SMALL, "--minutes", "0.02", "--session", str(other))
    with pytest.raises(SessionError, match="only a basic session records") as refused:
        replay_session(other, variant="basic", out=tmp_path / "replay", episodes=1)
    assert "\n" not in str(refused.value)


def one_line_error(capsys, main, *args: str) -> str:
    with pytest.raises(SystemExit) as stop:
        main(list(args))
    assert stop.value.code == 2
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip() and not line.startswith("usage:")]
    assert len(lines) == 1, lines
    return lines[0]


@pytest.mark.parametrize("damage", ["overwritten", "missing"])
def test_a_damaged_demonstration_is_refused_on_resume_and_replay_in_one_line(basic_session, tmp_path, capsys,
                                                                               damage):
    from tasks.reacher import main as reacher
    from tasks.replay import main as replay
    directory = tmp_path / "session"
    shutil.copytree(basic_session, directory)
    path = directory / DEMONSTRATION_FILE
    if damage == "missing":
        path.unlink()
    else:
        content = bytearray(path.read_bytes())
        content[len(content) // 2:len(content) // 2 + 64] = b"\xff" * 64
        path.write_bytes(bytes(content))
    expected = "is damaged" if damage == "overwritten" else "is missing"
    assert expected in one_line_error(capsys, reacher, *FAST, "--minutes", WHOLE, "--resume", str(directory))
    assert expected in one_line_error(capsys, replay, str(directory), "--episodes", "1", "--out", str(tmp_path / "out"))
    assert not (directory / "replay-basic").exists()


def test_a_basic_session_saved_without_its_demonstration_is_refused_by_replay_in_one_line(basic_session, tmp_path):
    directory = tmp_path / "session"
    shutil.copytree(basic_session, directory)
    state = directory / STATE_FILE
    payload = read_torch_file(state, SessionError, "state")
    payload["demonstration_digest"] = None  # as a state written before folders kept the demonstration
    state.write_bytes(torch_bytes(payload))
    (directory / DEMONSTRATION_FILE).unlink()
    with pytest.raises(SessionError, match="saved before session folders kept the demonstration") as refused:
        replay_session(directory, out=tmp_path / "replay", episodes=1)
    assert "\n" not in str(refused.value)
    assert replay_session(directory, variant="A", out=tmp_path / "A", episodes=1)["variant"] == "A"


def test_a_demonstration_that_cannot_be_written_stops_the_session_and_it_resumes_from_its_last_good_save(
        tmp_path, capsys, monkeypatch):
    import dcoach.session.store as store_module
    from tasks.reacher import main as reacher
    from tasks.teach import SAVE_FAILED_STATUS
    real_write = store_module.write_atomically

    def full_disk(path, write, binary=False):
        if Path(path).name == DEMONSTRATION_FILE:
            raise OSError(28, "No space left on device", str(path) + ".tmp")
        return real_write(path, write, binary)

    directory = tmp_path / "session"
    monkeypatch.setattr(store_module, "write_atomically", full_disk)
    with pytest.raises(SystemExit) as stop:
        reacher([*FAST, *BASIC, "--minutes", PART, "--session", str(directory)])
    assert stop.value.code == SAVE_FAILED_STATUS
    assert f"{DEMONSTRATION_FILE}: No space left on device" in capsys.readouterr().err
    assert not (directory / DEMONSTRATION_FILE).exists()
    assert SessionStore.open(directory)[0].demonstration_digest is None  # the last good save is before it
    monkeypatch.setattr(store_module, "write_atomically", real_write)
    teach("--minutes", PART, "--resume", str(directory))
    replay_session(directory, out=tmp_path / "replay", episodes=1)
    assert_same_policy(tmp_path / "replay" / "policy.pt", directory / "policy.pt")
