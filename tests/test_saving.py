"""Nothing lost when writing fails or files are damaged: a failing save stops the session at its
last good save, read-only and full places are refused up front, damaged state and logs are
refused, the log holds each correction once, and folders of one kind are not taken for another.

The full disk and the read-only place are real: a small tmpfs and a read-only bind mount (the
tests that need them are skipped, saying why, where this process may not mount)."""

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from dcoach import load_policy
from dcoach.arm.env import ArmEnv
from dcoach.checkpoint import read_torch_file
from dcoach.errors import CheckpointError, ConfigError, SessionError
from dcoach.evaluation.grid import grid_points
from dcoach.evaluation.sweep import SweepFolder
from dcoach.session import SessionStore
from dcoach.session.summary import SessionSummary
from tasks.teach import SAVE_FAILED_STATUS

ROOT = Path(__file__).resolve().parents[1]
FAST = ["--teacher", "sim", "--torch-threads", "1", "--quiet"]


def reacher(capsys, *args: str) -> tuple[int, str]:
    """Run python -m tasks.reacher in this process: (exit status, stderr)."""
    from tasks.reacher import main
    try:
        main([*FAST, *args])
        code = 0
    except SystemExit as stop:
        code = stop.code
    return code, capsys.readouterr().err


def command(capsys, main, *args: str) -> tuple[int, str]:
    try:
        main(list(args))
        code = 0
    except SystemExit as stop:
        code = stop.code
    return code, capsys.readouterr().err


def digest(directory: Path) -> dict[str, str]:
    return {str(path.relative_to(directory)): hashlib.sha256(path.read_bytes()).hexdigest()
            for path in sorted(directory.rglob("*")) if path.is_file()}


def one_line(text: str) -> str:
    lines = [line for line in text.splitlines() if line.strip() and not line.startswith("usage:")]
    assert len(lines) == 1 and "Traceback" not in text, text
    return lines[0]


def mount(*args: str) -> None:
    """mount(8) with `args`, or skip the test saying why it cannot."""
    result = subprocess.run(["mount", *args], capture_output=True, text=True)
    if result.returncode != 0:
        pytest.skip(f"cannot mount here (needs root with CAP_SYS_ADMIN): {result.stderr.strip()}")


def unmount(path: Path) -> None:
    subprocess.run(["umount", str(path)], check=True)


@pytest.fixture
def small_disk(tmp_path):
    """A 4 MB tmpfs: room for a session's first saves, not for many more."""
    place = tmp_path / "disk"
    place.mkdir()
    mount("-t", "tmpfs", "-o", "size=4m", "tmpfs", str(place))
    yield place
    unmount(place)


@pytest.fixture
def read_only(tmp_path, saved):
    """A read-only bind mount of a folder that holds a copy of a saved session (`ro/session`)."""
    source, place = tmp_path / "source", tmp_path / "ro"
    source.mkdir()
    place.mkdir()
    shutil.copytree(saved, source / "session")
    mount("--bind", "-o", "ro", str(source), str(place))
    probe = place / "probe"
    try:
        probe.touch()
    except OSError:
        pass
    else:  # an older mount(8) binds first and ignores ro
        probe.unlink()
        unmount(place)
        pytest.skip("this mount(8) made a writable bind mount")
    yield place
    unmount(place)


# One worker runs this module (pytest -n 2 --dist loadgroup): the module fixture below is made once.
pytestmark = pytest.mark.xdist_group("test_saving")


@pytest.fixture(scope="module")
def saved(tmp_path_factory) -> Path:
    """A 0.05-minute session folder (30 steps), to be copied, never changed."""
    from tasks.teach import run_teaching_command
    directory = tmp_path_factory.mktemp("saved") / "session"
    run_teaching_command("reacher", [*FAST, "--minutes", "0.05", "--session", str(directory)])
    return directory


def copy_of(saved: Path, tmp_path: Path, name: str = "copy") -> Path:
    return Path(shutil.copytree(saved, tmp_path / name))


def log_matches_the_steps(directory: Path) -> None:
    """The corrections log holds each correction of the saved state once, at its step."""
    store, state = SessionStore.open(directory)
    log = store.corrections()
    corrected = [int(row.split(",")[2]) for row in (directory / "costs.csv").read_text().splitlines()[1:]]
    assert len(log["step"]) == state["corrections"] == sum(corrected)
    assert list(log["step"]) == [step for step, flag in enumerate(corrected) if flag]


# -- a failing save stops the session -----------------------------------------------------------------------

def test_a_full_disk_stops_the_session_at_its_last_good_save_and_it_resumes_once_there_is_room(small_disk, capsys):
    directory = small_disk / "session"
    code, err = reacher(capsys, "--minutes", "0.25", "--save-seconds", "0.2", "--session", str(directory))
    line = one_line(err)
    assert code == SAVE_FAILED_STATUS, err
    assert "No space left on device" in line and "the last good save is at" in line
    assert f"--resume {directory} --minutes 0.25" in line
    assert not list(directory.rglob("*.tmp"))  # the failed temporaries gave their space back
    _, state = SessionStore.open(directory)
    steps = len(state["record"]["time"])
    assert 0 < steps < 150 and f"({steps} steps)" in line  # the message names the save that is there
    mount("-o", "remount,size=40m", str(small_disk))
    code, err = reacher(capsys, "--minutes", "0.25", "--resume", str(directory))
    assert code == 0, err
    assert json.loads((directory / "summary.json").read_text())["steps"] == 150
    log_matches_the_steps(directory)


def test_a_full_place_is_refused_up_front_and_a_failing_start_up_save_stops_before_teaching(tmp_path, capsys):
    place = tmp_path / "disk"
    place.mkdir()
    mount("-t", "tmpfs", "-o", "size=512k", "tmpfs", str(place))
    try:
        code, err = reacher(capsys, "--minutes", "0.5", "--session", str(place / "session"))
        assert code == 2 and "file system is full" in one_line(err)
        assert not (place / "session").exists()
    finally:
        unmount(place)
    # room for the state of the first save (0.7 MB), not for its policy.pt
    mount("-t", "tmpfs", "-o", "size=1200k", "tmpfs", str(place))
    try:
        code, err = reacher(capsys, "--minutes", "0.5", "--session", str(place / "session"))
        assert code == SAVE_FAILED_STATUS, err
        assert "policy.pt: No space left on device" in one_line(err) and "(0 steps)" in err
        assert not list(place.rglob("*.tmp"))
        _, state = SessionStore.open(place / "session")
        assert len(state["record"]["time"]) == 0  # stopped before the first step
    finally:
        unmount(place)


def test_read_only_places_are_refused_before_anything_runs(read_only, tmp_path, capsys):
    from tasks.evaluate import main as evaluate
    from tasks.replay import main as replay
    before = digest(read_only)
    for args, option in ((["--session", str(read_only / "new")], "--session"),
                         (["--out", str(read_only / "out")], "--out"),
                         (["--resume", str(read_only / "session")], "--resume")):
        code, err = reacher(capsys, "--minutes", "0.05", *args)
        assert code == 2 and f"{option} " in one_line(err) and "read-only file system" in err, err
    for main, args in ((replay, [str(read_only / "session")]),
                       (replay, [str(read_only / "session"), "--out", str(read_only / "replayed")]),
                       (evaluate, ["--task", "reacher", "--sessions", "1", "--minutes", "0.05",
                                   "--out", str(read_only / "evaluation")])):
        code, err = command(capsys, main, *args)
        assert code == 2 and "read-only file system" in one_line(err), err
    assert digest(read_only) == before


def test_a_file_where_a_folder_is_needed_is_refused(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    code, err = reacher(capsys, "--minutes", "0.05", "--session", str(tmp_path / "file" / "session"))
    assert code == 2 and "is a file, not a folder" in one_line(err)


# -- the corrections log is written once per correction ----------------------------------------------------

def test_a_write_failing_after_the_state_committed_duplicates_no_correction(tmp_path, capsys, monkeypatch):
    directory = tmp_path / "session"
    real_step, calls = ArmEnv.step, {"n": 0}

    def blocking_step(self, action):  # a folder in the way of summary.json's temporary file, from step 60 on
        calls["n"] += 1
        if calls["n"] == 60:
            while True:  # once a save writing that file now (in the background) has renamed it away
                try:
                    (directory / "summary.json.tmp").mkdir()
                    break
                except FileExistsError:
                    time.sleep(0.01)
        return real_step(self, action)

    monkeypatch.setattr(ArmEnv, "step", blocking_step)
    code, err = reacher(capsys, "--minutes", "0.2", "--save-seconds", "0.05", "--session", str(directory))
    assert code == SAVE_FAILED_STATUS and "summary.json" in one_line(err), err
    _, state = SessionStore.open(directory)
    assert 0 < len(state["record"]["time"]) < 120  # stopped at the first save that failed, not at the end
    monkeypatch.setattr(ArmEnv, "step", real_step)
    (directory / "summary.json.tmp").rmdir()
    code, err = reacher(capsys, "--minutes", "0.2", "--resume", str(directory))
    assert code == 0, err
    log_matches_the_steps(directory)


def test_the_saver_gives_back_only_corrections_whose_state_was_not_committed(tmp_path):
    import contextlib
    from dcoach.errors import SaveError
    from dcoach.session import CorrectionLog
    from dcoach.registry import task_spec
    from tasks.build import SessionSaver, build_session
    from tasks.session_plan import plan_session
    directory = tmp_path / "session"
    plan = plan_session(task_spec("reacher"), [*FAST, "--minutes", "0.1", "--session", str(directory)])
    with contextlib.ExitStack() as resources:
        parts = build_session(plan, resources)
        session, store = parts.session, parts.store
        log = next(observer for observer in parts.observers if isinstance(observer, CorrectionLog))

        def teach(steps: int) -> None:
            for _ in range(steps):
                log.on_step(session.step())

        teach(20)
        (directory / "summary.json.tmp").mkdir()  # fails after the state (and its log chunk) is committed
        with pytest.raises(SaveError, match="summary.json"):
            parts.save(session, True)
        assert log.pending == [] and store.log_chunks == 1
        with pytest.raises(SaveError):  # and nothing more is written by a saver that failed
            parts.save(session, True)
        (directory / "summary.json.tmp").rmdir()
        teach(20)
        pending = len(log.pending)
        (directory / "state.pt.tmp").mkdir()  # fails before the state is committed
        with pytest.raises(SaveError, match="state.pt"):
            SessionSaver(store, log, "reacher", plan.settings)(session, True)
        assert len(log.pending) == pending > 0 and store.log_chunks == 1
        (directory / "state.pt.tmp").rmdir()
        SessionSaver(store, log, "reacher", plan.settings)(session, True)
    assert log.pending == []
    log = store.corrections()
    assert len(log["step"]) == session.corrections and len(set(log["step"])) == len(log["step"])


def test_a_save_asked_while_the_previous_one_fails_writes_nothing(tmp_path, monkeypatch):
    import contextlib
    import threading
    from dcoach.errors import SaveError
    from dcoach.registry import task_spec
    from tasks.build import build_session
    from tasks.session_plan import plan_session
    plan = plan_session(task_spec("reacher"), [*FAST, "--minutes", "0.1", "--session", str(tmp_path / "session")])
    with contextlib.ExitStack() as resources:
        parts = build_session(plan, resources)
        writes, written = [], threading.Event()

        def failing_save(*args, **kwargs):  # the disk fills up under the first background write
            writes.append(args)
            written.wait()
            raise OSError(28, "No space left on device")
        monkeypatch.setattr(parts.store, "save", failing_save)
        parts.save(parts.session, False)
        threading.Timer(0.1, written.set).start()
        with pytest.raises(SaveError, match="No space left"):
            parts.save(parts.session, False)  # waits for the first, which failed: no second write begins
        assert len(writes) == 1


# -- damaged state is refused ------------------------------------------------------------------------------

def overwrite(path: Path, offset: int, data: bytes) -> None:
    content = bytearray(path.read_bytes())
    content[offset:offset + len(data)] = data
    path.write_bytes(bytes(content))


def pickled_chunk(path: Path) -> None:
    with open(path, "wb") as stream:
        np.savez(stream, image=np.array([{"not": "an array"}], dtype=object))


@pytest.mark.parametrize("damage, message", [
    (lambda d: overwrite(d / "state.pt", (d / "state.pt").stat().st_size // 2, b"\xff" * 64), "checksum"),
    (lambda d: overwrite(d / "state.pt", (d / "state.pt").stat().st_size // 3, b"\x07" * 1024), "checksum"),
    (lambda d: (d / "state.pt").write_text("hello world\n"), "state.pt is corrupt: it is truncated or not a PyTorch file"),
    (lambda d: (d / "corrections" / "000000.npz").write_bytes((d / "corrections" / "000000.npz").read_bytes()[:5000]),
     "000000.npz is damaged"),
    (lambda d: (d / "corrections" / "000000.npz").write_bytes(os.urandom(5000)), "000000.npz is damaged"),
    (lambda d: pickled_chunk(d / "corrections" / "000000.npz"), "000000.npz is damaged"),
], ids=["state-64-bytes", "state-1k-in-the-buffer", "state-text", "chunk-truncated", "chunk-random", "chunk-pickled"])
def test_damaged_state_or_log_is_refused_and_left_as_it_was(saved, tmp_path, capsys, damage, message):
    directory = copy_of(saved, tmp_path)
    damage(directory)
    before = digest(directory)
    code, err = reacher(capsys, "--minutes", "0.1", "--resume", str(directory))
    assert code == 2 and message in one_line(err), err
    assert "allow_pickle" not in err
    assert digest(directory) == before  # the good policy.pt and the damage both still there


def test_a_pickled_chunk_of_a_log_read_directly_is_refused_without_suggesting_pickles(saved, tmp_path):
    store, _ = SessionStore.open(copy_of(saved, tmp_path))
    pickled_chunk(store.directory / "corrections" / "000000.npz")
    with pytest.raises(SessionError, match="pickled objects") as refused:
        store.corrections()
    assert "allow_pickle" not in str(refused.value)


@pytest.mark.parametrize("content", [b"hello world\n", os.urandom(5000), Path("/etc/passwd").read_bytes()],
                         ids=["text", "random", "passwd"])
def test_files_that_are_not_checkpoints_are_refused_in_one_line(tmp_path, capsys, content):
    from tasks.evaluate import main as evaluate
    path = tmp_path / "policy.pt"
    path.write_bytes(content)
    with pytest.raises(CheckpointError, match="is corrupt or not a checkpoint"):
        load_policy(path)
    code, err = command(capsys, evaluate, "--task", "reacher", "--policy", str(path), "--episodes", "1")
    assert code == 2 and "is corrupt or not a checkpoint" in one_line(err)
    code, err = reacher(capsys, "--minutes", "0.05", "--teacher", f"policy:{path}")
    assert code == 2 and "is corrupt or not a checkpoint" in one_line(err)


def test_a_damaged_policy_checkpoint_is_refused(saved, tmp_path):
    path = Path(shutil.copy(saved / "policy.pt", tmp_path / "policy.pt"))
    overwrite(path, path.stat().st_size // 2, b"\xff" * 64)
    with pytest.raises(CheckpointError, match="checksum"):
        read_torch_file(path, CheckpointError, "policy")


# -- folders stopped early, damaged manifests, folders of another kind -------------------------------------------

def test_a_folder_killed_before_its_first_state_resumes_from_the_beginning(saved, tmp_path, capsys):
    directory = tmp_path / "session"
    script = f"""
import os, signal
import dcoach.session.store as store
store.torch_bytes = lambda payload: os.kill(os.getpid(), signal.SIGKILL)  # killed as the first state is written
from tasks.teach import run_teaching_command
run_teaching_command("reacher", {[*FAST, "--minutes", "0.05", "--session", str(directory)]!r})
"""
    result = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=300,
                            env=dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT)))
    assert result.returncode == -signal.SIGKILL, result.stderr
    assert (directory / "session.json").is_file() and not (directory / "state.pt").exists()
    code, err = reacher(capsys, "--minutes", "0.05", "--session", str(directory))
    assert code == 2 and f"--resume {directory}" in one_line(err)
    from tasks.teach import run_teaching_command
    run_teaching_command("reacher", [*FAST[:-1], "--minutes", "0.05", "--resume", str(directory)])
    assert "stopped before its first save: starting it from the beginning" in capsys.readouterr().out
    assert (directory / "costs.csv").read_text() == (saved / "costs.csv").read_text()  # the same session


@pytest.mark.parametrize("change, message", [
    (lambda manifest: manifest.pop("settings"), "its 'settings' is missing"),
    (lambda manifest: manifest["settings"]["agent"].update(batch_size="eight"), "batch_size must be an int"),
], ids=["no-settings", "batch-size-eight"])
def test_a_damaged_manifest_is_refused_by_resume_and_replay(saved, tmp_path, capsys, change, message):
    from tasks.replay import main as replay
    directory = copy_of(saved, tmp_path)
    manifest = json.loads((directory / "session.json").read_text())
    change(manifest)
    (directory / "session.json").write_text(json.dumps(manifest))
    before = digest(directory)
    code, err = reacher(capsys, "--minutes", "0.1", "--resume", str(directory))
    assert code == 2 and message in one_line(err), err
    code, err = command(capsys, replay, str(directory), "--episodes", "1")
    assert code == 2 and message in one_line(err), err
    assert digest(directory) == before


def sweep_manifest(sessions: int = 1) -> dict:
    return {"task": "reacher", "variants": ["A"], "sessions": sessions, "minutes": 0.05, "seed": 0, "grid": {},
            "session_options": [], "demonstration_minutes": 2.0, "teacher": "sim", "code_version": "test"}


def test_a_corrupt_sweep_manifest_is_refused(tmp_path):
    for damaged in ('{"task": "reach', "{}", '{"seed": 0}'):
        (tmp_path / "sweep.json").write_text(damaged)
        with pytest.raises(ConfigError, match="sweep.json is damaged"):
            SweepFolder(tmp_path).open(sweep_manifest())


def test_a_truncated_sweep_result_counts_as_not_done(saved, tmp_path):
    folder = SweepFolder(tmp_path / "sweep")
    folder.open(sweep_manifest(sessions=2))
    [point] = grid_points([])
    summary = SessionSummary.from_dict(json.loads((saved / "summary.json").read_text()))
    for index in (0, 1):
        folder.save_result(point, "A", index, summary, "test")
    path = folder.result_path(point, "A", 0)
    path.write_text(path.read_text()[:100])
    assert folder.unfinished([point], ["A"], 2) == [(point, "A", 0)]
    assert folder.result(point, "A", 0) is None and folder.result(point, "A", 1) is not None
    assert len(folder.finished()) == 1


def test_folders_of_one_kind_are_refused_where_another_is_expected(saved, tmp_path, capsys):
    from tasks.evaluate import main as evaluate
    session = copy_of(saved, tmp_path, "session")
    before = digest(session)
    code, err = command(capsys, evaluate, "--task", "reacher", "--sessions", "1", "--minutes", "0.05",
                        "--out", str(session))
    assert code == 2 and "holds a teaching session" in one_line(err)
    assert digest(session) == before  # its summary.json is the session's still
    with pytest.raises(ConfigError, match="holds a teaching session"):
        SweepFolder(session).open(sweep_manifest())
    sweep = tmp_path / "sweep"
    SweepFolder(sweep).open(sweep_manifest())
    for option in ("--session", "--resume"):
        code, err = reacher(capsys, "--minutes", "0.05", option, str(sweep))
        assert code == 2 and "holds a sweep" in one_line(err)
    assert sorted(path.name for path in sweep.iterdir()) == ["sweep.json"]



def test_replay_refuses_to_write_into_a_session_folder(saved, tmp_path, capsys):
    from tasks.replay import main as replay
    session = copy_of(saved, tmp_path, "session")
    before = digest(session)
    code, err = command(capsys, replay, str(saved), "--out", str(session), "--episodes", "1")
    assert code == 2 and "--out" in one_line(err) and "holds a teaching session" in err, err
    assert digest(session) == before  # its policy.pt and summary.json are the session's still
