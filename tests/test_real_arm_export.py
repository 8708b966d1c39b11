"""Sessions on the real arm (the emulator over a pty, its camera stream) keep what the policy saw
in their folders, and export from it: whole, and stopped, crashed in a save and resumed."""

from __future__ import annotations

import dataclasses
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dcoach.arm.calibration import EXAMPLE_CALIBRATION, Calibration
from dcoach.datasets import export_session, read_dataset
from dcoach.errors import DatasetError
from dcoach.session import SessionStore
from dcoach.session.frames import FrameLog, FrameRecording
from dcoach.session.record import SessionRecord
from dcoach.arm.suite import reaching as reacher
from tasks.teach import run_teaching_command
from tests.emulated_arm import emulated_arm
from tests.lerobot_reading import needs_lerobot, read_with_lerobot

pytest.importorskip("av", reason="the datasets extra (PyAV) is in requirements.lock: make installs it")
pytestmark = pytest.mark.xdist_group("test_real_arm_export")  # its module fixture: three sessions on the emulator

# alpha 1: the teacher corrects nearly every step, so the corrections log holds nearly every image
# the session saw; 1-second episodes of 10 steps; a save every second of wall time (several
# chunks of frames in a few seconds of teaching)
SESSION = ["--teacher", "sim", "--alpha", "1", "--torch-threads", "1", "--quiet", "--episode-seconds", "1",
           "--save-seconds", "1"]
VIDEO = "observation.images.overhead"
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def real_sessions(tmp_path_factory) -> dict[str, Path]:
    """'whole': 30 steps in one run; 'resumed': 18 steps, a save that died between its frames and
    its state, then resumed to 36 steps; 'interrupted': a command stopped by SIGINT (as Ctrl-C
    sends) a few steps into a minute."""
    root = tmp_path_factory.mktemp("real-sessions")
    # the example calibration with a patient bus: a loaded machine can hold a reply up for longer
    calibration = root / "calibration.toml"
    calibration.write_text(dataclasses.replace(Calibration.load(EXAMPLE_CALIBRATION), reply_timeout=0.2,
                                               retries=5).to_toml())
    with emulated_arm() as arm:
        options = [*SESSION, *arm.options(), "--calibration", str(calibration)]
        whole, resumed = root / "whole", root / "resumed"
        run_teaching_command("reacher", [*options, "--minutes", "0.05", "--session", str(whole)])
        run_teaching_command("reacher", [*options, "--minutes", "0.03", "--session", str(resumed)])
        # what a save killed after its frames chunk leaves: a chunk the state does not name
        store, _ = SessionStore.open(resumed)
        np.savez_compressed(resumed / "frames" / f"{store.frame_chunks:06d}.npz",
                            observation=np.zeros((5, 64, 64, 3), dtype=np.uint8))
        run_teaching_command("reacher", [*options, "--minutes", "0.06", "--resume", str(resumed)])
        interrupted = root / "interrupted"
        process = subprocess.Popen([sys.executable, "-m", "tasks.reacher", *(o for o in options if o != "--quiet"),
                                    "--progress-seconds", "0.5", "--minutes", "1", "--session", str(interrupted)],
                                   cwd=ROOT, env=dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT)),
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        assert "cost" in process.stdout.readline()  # the loop is running
        process.send_signal(signal.SIGINT)
        _, stderr = process.communicate(timeout=120)
        assert process.returncode == 130, stderr
    return {"whole": whole, "resumed": resumed, "interrupted": interrupted}


def exported(session: Path, out: Path) -> tuple[dict, SessionRecord, dict[str, np.ndarray], SessionStore]:
    summary = export_session(session, out)
    store, state = SessionStore.open(session)
    return summary, SessionRecord.from_state(state["record"]), store.corrections(), store


def test_a_real_arm_session_records_its_frames_and_exports_them(real_sessions, tmp_path):
    summary, record, log, store = exported(real_sessions["whole"], tmp_path / "dataset")
    assert store.records_frames and store.frame_chunks >= 2  # written in chunks, as it went
    assert summary["images"] == "recorded" and summary["frames"] == len(record.time) == 30
    frames = read_dataset(tmp_path / "dataset")
    assert frames.episode_lengths == [10, 10, 10] and np.array_equal(frames.columns["episode_index"], record.episode)
    images, recorded = frames.images(VIDEO), store.frames()
    assert images.shape == (30, 64, 64, 3) and np.array_equal(images, recorded["observation"])
    # what the session saw: the images its learner was given with each correction, nearly every step's
    assert len(log["step"]) >= 20 and np.array_equal(images[log["step"]], log["image"])
    assert np.array_equal(frames.columns["observation.state"], recorded["state"])
    assert np.array_equal(frames.columns["action"], np.asarray(record.action, dtype=np.float32))
    assert np.array_equal(frames.columns["next.done"], [step % 10 == 9 for step in range(30)])


def test_a_resumed_real_arm_session_appends_its_frames_and_drops_an_uncommitted_chunk(real_sessions, tmp_path):
    summary, record, log, store = exported(real_sessions["resumed"], tmp_path / "dataset")
    assert summary["images"] == "recorded" and summary["frames"] == len(record.time) == 36
    frames = read_dataset(tmp_path / "dataset")
    # the episode the first run stopped in ends there (a real world is not rewound); the last is cut short
    assert frames.episode_lengths == [10, 8, 10, 8] and list(np.unique(record.episode)) == [0, 1, 2, 3]
    assert np.array_equal(np.flatnonzero(frames.columns["next.done"]), [9, 17, 27])
    images = frames.images(VIDEO)
    assert len(log["step"]) >= 24 and np.array_equal(images[log["step"]], log["image"])
    assert np.array_equal(images, store.frames()["observation"]) and images[18:].any()


def test_a_real_arm_session_stopped_with_ctrl_c_keeps_a_frame_for_each_step_it_took(real_sessions, tmp_path):
    summary, record, log, store = exported(real_sessions["interrupted"], tmp_path / "dataset")
    assert 0 < summary["frames"] == len(record.time) < 600 and summary["images"] == "recorded"
    frames = read_dataset(tmp_path / "dataset")
    assert sum(frames.episode_lengths) == len(record.time)
    assert len(log["step"]) > 0 and np.array_equal(frames.images(VIDEO)[log["step"]], log["image"])


def test_frames_that_do_not_match_the_steps_are_refused(real_sessions, tmp_path):
    session = tmp_path / "session"
    whole = real_sessions["whole"]
    for path in whole.rglob("*"):  # a copy whose state names one chunk of frames fewer than it holds
        if path.is_file():
            (session / path.relative_to(whole)).parent.mkdir(parents=True, exist_ok=True)
            (session / path.relative_to(whole)).write_bytes(path.read_bytes())
    store, state = SessionStore.open(session)
    store.frame_chunks, store.frame_digests = store.frame_chunks - 1, store.frame_digests[:-1]
    store.save(state, None)
    with pytest.raises(DatasetError, match=r"holds \d+ of them for 30 steps"):
        export_session(session, tmp_path / "dataset")


def test_a_real_arm_session_is_resumed_on_the_real_arm_only(real_sessions, capsys):
    with pytest.raises(SystemExit) as stopped:
        run_teaching_command("reacher", [*SESSION, "--minutes", "0.1", "--resume", str(real_sessions["whole"])])
    assert stopped.value.code == 2
    assert f"{real_sessions['whole']} ran on the real arm: resume it there (--backend real)" in capsys.readouterr().err
    store, state = SessionStore.open(real_sessions["whole"])
    assert len(state["record"]["time"]) == 30  # nothing was taught in simulation


@needs_lerobot
def test_lerobots_own_loader_reads_a_resumed_real_arm_session(real_sessions, tmp_path):
    export_session(real_sessions["resumed"], tmp_path / "dataset")
    store, state = SessionStore.open(real_sessions["resumed"])
    record, log = SessionRecord.from_state(state["record"]), store.corrections()
    loaded = read_with_lerobot(tmp_path / "dataset", tmp_path)
    assert list(loaded["meta.episode_lengths"]) == [10, 8, 10, 8]
    assert np.array_equal(loaded["episode_index"], record.episode)
    images = np.round(loaded[VIDEO] * 255).astype(np.uint8).transpose(0, 2, 3, 1)  # its (N, C, H, W) in [0, 1]
    assert np.array_equal(images[log["step"]], log["image"])


def test_frames_are_one_a_step_and_belong_to_the_folder_once_its_state_is_saved(tmp_path):
    env, log = reacher.make_env(), FrameLog()
    recording = FrameRecording(env, log)
    observation, _ = recording.reset(seed=0)
    seen, states = [], []
    for step in range(8):
        seen.append(observation.copy())
        states.append(env.unwrapped.state())
        observation, *_ = recording.step(np.array([0.5, -0.5 + 0.1 * step], dtype=np.float32))
    env.close()
    store = SessionStore.create(tmp_path / "session", "reacher", {"seed": 0, "agent_seed": 1, "teacher_seed": 2,
                                                                  "settings": {}, "records_frames": True})
    taken = log.take()
    store.save({"steps": 5}, None, frames={name: rows[:5] for name, rows in taken.items()})
    (tmp_path / "session" / "state.pt.tmp").mkdir()  # the next save dies after its frames, before its state
    rest = {name: rows[5:] for name, rows in taken.items()}
    with pytest.raises(OSError):
        store.save({"steps": 8}, None, frames=rest)
    assert (tmp_path / "session" / "frames" / "000001.npz").is_file()
    reopened, state = SessionStore.open(tmp_path / "session")
    assert state == {"steps": 5} and reopened.records_frames and reopened.frame_chunks == 1
    frames = reopened.frames()
    assert np.array_equal(frames["observation"], seen[:5]) and np.array_equal(frames["state"], states[:5])
    (tmp_path / "session" / "state.pt.tmp").rmdir()
    reopened.save({"steps": 8}, None, frames=rest)  # a resume's save writes that chunk again
    frames = SessionStore.open(tmp_path / "session")[0].frames()
    assert np.array_equal(frames["observation"], seen) and np.array_equal(frames["state"], states)
