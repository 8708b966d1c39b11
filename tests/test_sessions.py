"""Sessions that survive: --session / --resume, exact continuation, atomic saves, refused folders."""

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch

from dcoach import load_policy
from dcoach.errors import SessionError
from dcoach.session import SessionStore
from dcoach.arm.env import ArmEnv
from tasks.replay import replay_session
from tasks.teach import run_teaching_command

ROOT = Path(__file__).resolve().parents[1]
FAST = ["--teacher", "sim", "--torch-threads", "1", "--quiet"]


def teach(*args: str) -> dict:
    """A reacher session of `args`; a new one teaches the full method, A, unless `args` name a variant
    (its autoencoder and freezing state are what a resume has most to restore)."""
    full_method = [] if "--resume" in args or "--variant" in args else ["--variant", "A"]
    return run_teaching_command("reacher", [*FAST, *full_method, *args])


def same_weights(a: Path, b: Path) -> bool:
    first, _ = load_policy(a)
    second, _ = load_policy(b)
    return all(torch.equal(x, y) for x, y in zip(first.state_dict().values(), second.state_dict().values()))


def folder_digest(directory: Path) -> dict[str, str]:
    return {str(path.relative_to(directory)): hashlib.sha256(path.read_bytes()).hexdigest()
            for path in sorted(directory.rglob("*")) if path.is_file()}


# One worker runs this module (pytest -n 2 --dist loadgroup): the module fixture below is made once.
pytestmark = pytest.mark.xdist_group("test_sessions")


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory) -> Path:
    """A 0.25-minute session run without a stop (150 steps: the stops below fall mid-episode)."""
    directory = tmp_path_factory.mktemp("whole") / "session"
    teach("--minutes", "0.25", "--session", str(directory))
    return directory


def test_stop_and_resume_ends_exactly_as_the_uninterrupted_session(uninterrupted, tmp_path):
    directory = tmp_path / "session"
    teach("--minutes", "0.1", "--session", str(directory))
    first = json.loads((directory / "summary.json").read_text())
    assert first["steps"] == 60
    summary = teach("--minutes", "0.25", "--resume", str(directory))
    assert summary.steps == 150
    assert (directory / "costs.csv").read_text() == (uninterrupted / "costs.csv").read_text()
    assert same_weights(directory / "policy.pt", uninterrupted / "policy.pt")
    whole = json.loads((uninterrupted / "summary.json").read_text())
    for key in ("corrections", "final_cost", "teacher_cost", "home_cost", "ae_error"):
        assert getattr(summary, key) == whole[key], key


def test_the_corrections_log_holds_every_correction_with_its_image(uninterrupted):
    store, state = SessionStore.open(uninterrupted, task="reacher")
    log = store.corrections()
    summary = json.loads((uninterrupted / "summary.json").read_text())
    assert len(log["step"]) == summary["corrections"] == state["corrections"]
    assert log["image"].shape == (summary["corrections"], 64, 64, 3) and log["image"].dtype == np.uint8
    assert np.all(np.abs(log["h"]).sum(axis=1) > 0)
    np.testing.assert_allclose(log["label"], np.clip(log["action"] + 0.3 * log["h"], -1, 1), atol=1e-6)
    corrected = [int(row.split(",")[2]) for row in (uninterrupted / "costs.csv").read_text().splitlines()[1:]]
    assert list(log["step"]) == [i for i, flag in enumerate(corrected) if flag]


def test_replaying_the_log_with_the_same_variant_rebuilds_the_policy_and_others_differ(uninterrupted, tmp_path):
    same = replay_session(uninterrupted, out=tmp_path / "A", episodes=1)
    assert same["corrections"] == json.loads((uninterrupted / "summary.json").read_text())["corrections"]
    assert same_weights(tmp_path / "A" / "policy.pt", uninterrupted / "policy.pt")
    assert same["mean_cost"] == same["session_mean_cost"]
    other = replay_session(uninterrupted, variant="C", out=tmp_path / "C", episodes=1)
    assert other["variant"] == "C" and not same_weights(tmp_path / "C" / "policy.pt", uninterrupted / "policy.pt")
    with pytest.raises(SessionError, match="holds an earlier replay .*add --force to overwrite it"):
        replay_session(uninterrupted, variant="A", out=tmp_path / "C", episodes=1)  # C's policy stays
    assert not same_weights(tmp_path / "C" / "policy.pt", uninterrupted / "policy.pt")
    replay_session(uninterrupted, variant="A", out=tmp_path / "C", episodes=1, force=True)
    assert same_weights(tmp_path / "C" / "policy.pt", uninterrupted / "policy.pt")


def test_a_save_killed_halfway_leaves_the_last_save_loadable(tmp_path):
    directory = tmp_path / "session"
    teach("--minutes", "0.05", "--session", str(directory))
    before = (directory / "state.pt").read_bytes()
    # Another process saves again but dies halfway through writing the state (the only file it writes).
    script = f"""
import os
from dcoach.session import SessionStore
store, state = SessionStore.open({str(directory)!r})
state["corrections"] = -1
def dying_fsync(fd):
    os.ftruncate(fd, os.fstat(fd).st_size // 2)
    os._exit(9)
os.fsync = dying_fsync
store.save(state, None)
"""
    result = subprocess.run([sys.executable, "-c", script], cwd=ROOT, env=dict(os.environ, PYTHONPATH=str(ROOT)),
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 9, result.stderr
    assert (directory / "state.pt.tmp").exists()
    assert (directory / "state.pt").read_bytes() == before
    store, state = SessionStore.open(directory, task="reacher")
    assert state["corrections"] > 0 and len(state["record"]["time"]) == 30
    summary = teach("--minutes", "0.1", "--resume", str(directory))
    assert summary.steps == 60


def test_ctrl_c_during_a_session_leaves_a_resumable_folder(uninterrupted, tmp_path):
    directory = tmp_path / "session"
    env = dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT))
    process = subprocess.Popen([sys.executable, "-m", "tasks.reacher", *FAST[:-1], "--variant", "A",
                                "--minutes", "0.25",
                                "--progress-seconds", "0.5", "--session", str(directory)],
                               cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert "cost" in process.stdout.readline()  # the loop is running
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    assert f"--resume {directory}" in stderr
    stopped = json.loads((directory / "summary.json").read_text())
    assert stopped["interrupted"] and stopped["stopped_by"] == "SIGINT" and 0 < stopped["steps"] < 150
    summary = teach("--minutes", "0.25", "--resume", str(directory))
    assert summary.steps == 150 and not summary.interrupted
    assert same_weights(directory / "policy.pt", uninterrupted / "policy.pt")


@pytest.mark.parametrize("name, status", [("SIGTERM", 143), ("SIGHUP", 129)])
def test_sigterm_and_a_closed_terminal_save_the_session_too(tmp_path, name, status):
    directory = tmp_path / "session"
    env = dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT))
    process = subprocess.Popen([sys.executable, "-m", "tasks.reacher", *FAST[:-1], "--minutes", "30",
                                "--progress-seconds", "0.5", "--session", str(directory)],
                               cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert "cost" in process.stdout.readline()
    time.sleep(0.3)
    process.send_signal(getattr(signal, name))
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == status, stderr
    _, state = SessionStore.open(directory, task="reacher")
    summary = json.loads((directory / "summary.json").read_text())
    assert len(state["record"]["time"]) == summary["steps"] > 0 and summary["stopped_by"] == name


def test_an_exception_in_the_loop_still_saves_what_was_done(tmp_path, monkeypatch):
    directory = tmp_path / "session"
    real_step = ArmEnv.step
    calls = {"n": 0}

    def failing_step(self, action):
        calls["n"] += 1
        if calls["n"] == 45:
            raise OSError("the device went away")
        return real_step(self, action)

    monkeypatch.setattr(ArmEnv, "step", failing_step)
    with pytest.raises(OSError, match="went away"):
        teach("--minutes", "1", "--session", str(directory))
    _, state = SessionStore.open(directory, task="reacher")
    assert len(state["record"]["time"]) == 44


def refused(capsys, *args: str) -> str:
    with pytest.raises(SystemExit) as exit_info:
        teach(*args)
    assert exit_info.value.code == 2
    return capsys.readouterr().err


def test_unusable_session_folders_are_refused_and_left_unchanged(uninterrupted, tmp_path, capsys):
    unchanged = folder_digest(uninterrupted)
    assert "already holds a teaching session" in refused(capsys, "--session", str(uninterrupted))
    assert "differs from the session's A" in refused(capsys, "--resume", str(uninterrupted), "--variant", "B")
    assert "--centred-input False differs from the session's True" in refused(
        capsys, "--resume", str(uninterrupted), "--no-centred-input")
    assert "holds no teaching session" in refused(capsys, "--resume", str(tmp_path / "nothing"))
    assert folder_digest(uninterrupted) == unchanged

    foreign = tmp_path / "pusher"
    run_teaching_command("pusher", [*FAST, "--minutes", "0.02", "--session", str(foreign)])
    digest = folder_digest(foreign)
    assert "of the 'pusher' task, not 'reacher'" in refused(capsys, "--resume", str(foreign))
    assert folder_digest(foreign) == digest

    corrupt = tmp_path / "corrupt"
    teach("--minutes", "0.02", "--session", str(corrupt))
    state = corrupt / "state.pt"
    state.write_bytes(state.read_bytes()[:1000])
    digest = folder_digest(corrupt)
    assert "state.pt is corrupt" in refused(capsys, "--resume", str(corrupt))
    assert folder_digest(corrupt) == digest

    manifest = json.loads((corrupt / "session.json").read_text())
    (corrupt / "session.json").write_text(json.dumps({**manifest, "version": 99}))
    digest = folder_digest(corrupt)
    assert "format version 99" in refused(capsys, "--resume", str(corrupt))
    assert folder_digest(corrupt) == digest


def test_store_refuses_a_folder_with_a_missing_log_chunk(uninterrupted, tmp_path):
    import shutil
    copy = tmp_path / "copy"
    shutil.copytree(uninterrupted, copy)
    next(iter(sorted((copy / "corrections").glob("*.npz")))).unlink()
    with pytest.raises(SessionError, match="chunk 000000.npz is missing"):
        SessionStore.open(copy)


def test_the_replay_command_refuses_a_folder_without_a_session(tmp_path, capsys):
    from tasks.replay import main
    with pytest.raises(SystemExit) as exit_info:
        main([str(tmp_path)])
    assert exit_info.value.code == 2 and "holds no teaching session" in capsys.readouterr().err


def test_a_coach_session_on_states_resumes_exactly(tmp_path):
    whole, part = tmp_path / "whole", tmp_path / "part"
    coach = ["--variant", "coach", "--obs", "state"]
    teach(*coach, "--minutes", "0.25", "--session", str(whole))
    teach(*coach, "--minutes", "0.1", "--session", str(part))
    summary = teach("--minutes", "0.25", "--resume", str(part))
    assert summary.variant == "coach" and summary.obs == "state" and summary.steps == 150
    assert (part / "costs.csv").read_text() == (whole / "costs.csv").read_text()
    first, metadata = load_policy(part / "policy.pt")
    second, _ = load_policy(whole / "policy.pt")
    assert metadata["kind"] == "coach-rbf" and np.array_equal(first.weights, second.weights)
    log = SessionStore.open(part)[0].corrections()
    assert log["image"].dtype == np.float32 and log["image"].shape[1:] == (7,)  # the states, unrounded
    with pytest.raises(SessionError, match="the session's variant is coach, --variant C: COACH learns from h"):
        replay_session(part, variant="C")


def test_a_session_taught_by_the_human_like_teacher_resumes_exactly(tmp_path):
    whole, part = tmp_path / "whole", tmp_path / "part"
    human = ["--teacher-preset", "human", "--teacher-delay-spread", "0.5", "--fatigue", "0.001", "--credit-window", "0.8"]
    teach(*human, "--minutes", "0.15", "--session", str(whole))
    teach(*human, "--minutes", "0.06", "--session", str(part))
    summary = teach("--minutes", "0.15", "--resume", str(part))
    assert summary.settings["teacher"]["delay"] == 0.4 and summary.settings["teacher"]["one_dimension"]
    assert (part / "costs.csv").read_text() == (whole / "costs.csv").read_text()
    assert same_weights(part / "policy.pt", whole / "policy.pt")
    replay_session(part, out=tmp_path / "replay", episodes=1)  # the credited rows replay exactly
    assert same_weights(tmp_path / "replay" / "policy.pt", part / "policy.pt")


@pytest.mark.parametrize("noisy", [
    ["--teacher-direction-noise", "30", "--teacher-direction-bias", "15", "--teacher-threshold", "0.05"],
    ["--teacher-absolute", "--teacher-action-noise", "0.5", "--teacher-magnitude-noise", "2"]],
    ids=["relative", "absolute"])
def test_a_session_taught_by_a_noisy_teacher_resumes_and_replays_exactly(noisy, tmp_path):
    whole, part = tmp_path / "whole", tmp_path / "part"
    teach(*noisy, "--minutes", "0.15", "--session", str(whole))
    teach(*noisy, "--minutes", "0.06", "--session", str(part))
    summary = teach("--minutes", "0.15", "--resume", str(part))
    teacher = summary.settings["teacher"]
    assert teacher["absolute"] == ("--teacher-absolute" in noisy) and (teacher["direction_noise"] or teacher["action_noise"])
    assert (part / "costs.csv").read_text() == (whole / "costs.csv").read_text()
    assert same_weights(part / "policy.pt", whole / "policy.pt")
    assert 0 < summary.corrections < summary.steps
    log = SessionStore.open(part)[0].corrections()
    steps = np.abs(log["label"] - log["action"])
    if teacher["absolute"]:  # the teacher's actions, not a step of e = 0.3 from the agent's
        assert not np.any(log["h"]) and not np.all(np.isclose(steps, 0.3) | np.isclose(steps, 0.0))
    else:
        assert np.all(np.abs(log["h"]).sum(axis=1) > 0)
    replay_session(part, out=tmp_path / "replay", episodes=1)
    assert same_weights(tmp_path / "replay" / "policy.pt", part / "policy.pt")


def test_an_hg_dagger_session_resumes_exactly_and_scores_its_policy_alone(tmp_path):
    whole, part = tmp_path / "whole", tmp_path / "part"
    options = ["--variant", "hg-dagger", "--teacher-delay", "0.3", "--held-out-episodes", "1"]
    teach(*options, "--minutes", "0.15", "--session", str(whole))
    teach(*options, "--minutes", "0.06", "--session", str(part))
    summary = teach(*options, "--minutes", "0.15", "--resume", str(part))
    assert (part / "costs.csv").read_text() == (whole / "costs.csv").read_text()
    assert same_weights(part / "policy.pt", whole / "policy.pt")
    assert summary.variant == "hg-dagger" and 0 < summary.corrections < summary.steps
    assert summary.held_out_episodes == 1 and summary.held_out_cost > 0


def test_an_image_policy_teaches_as_the_simulated_teachers_oracle_and_a_resume_keeps_it(tmp_path, capsys):
    from dcoach.policy_teacher import PolicyOracle
    from dcoach.registry import task_spec
    teach("--minutes", "0.05", "--out", str(tmp_path / "teacher"), "--seed", "5")
    checkpoint = tmp_path / "teacher" / "policy.pt"
    policy, _ = load_policy(checkpoint)
    env = PolicyOracle(task_spec("reacher").make_env(), policy)
    observation, info = env.reset(seed=3)
    np.testing.assert_array_equal(info["teacher_action"], policy.act(observation))
    observation, _, _, _, info = env.step(info["teacher_action"])
    np.testing.assert_array_equal(info["teacher_action"], policy.act(observation))
    env.close()
    session = tmp_path / "session"
    summary = teach("--teacher", f"policy:{checkpoint}", "--minutes", "0.05", "--session", str(session))
    manifest = json.loads((session / "session.json").read_text())
    assert manifest["teacher_policy"]["path"] == str(checkpoint.resolve())
    sim = teach("--minutes", "0.05", "--out", str(tmp_path / "sim"))
    assert summary.teacher_cost != sim.teacher_cost  # the references are the policy's, not the expert's
    other = tmp_path / "other.pt"
    other.write_bytes(checkpoint.read_bytes()[:-1] + b"x")
    for teacher, message in ((f"policy:{other}", "is not the checkpoint this session was taught by"),
                             ("sim", "was taught by the policy")):
        assert message in refused(capsys, "--teacher", teacher, "--minutes", "0.1", "--resume", str(session))
    resumed = teach("--teacher", f"policy:{checkpoint}", "--minutes", "0.1", "--resume", str(session))
    assert resumed.steps == 60


@pytest.mark.parametrize("task, groups", [("car_racing", ((0,), (1, 2))), ("duckie", ((0,), (1,)))])
def test_the_car_and_the_duckie_take_partial_absolute_corrections_in_their_action_space(task, groups, tmp_path):
    partial = "|".join(",".join(str(d) for d in group) for group in groups)
    summary = run_teaching_command(task, [*FAST, "--minutes", "0.02", "--session", str(tmp_path / "s"),
                                          "--teacher-absolute", "--teacher-partial", partial,
                                          "--teacher-direction-noise", "30"])
    assert summary.corrections > 0 and summary.settings["teacher"]["feedback_groups"] == groups
    log = SessionStore.open(tmp_path / "s")[0].corrections()
    for action, label in zip(log["action"], log["label"]):
        changed = [group for group in groups if np.any(label[list(group)] != action[list(group)])]
        assert len(changed) <= 1, (action, label)  # one group corrected, the others the agent's own
