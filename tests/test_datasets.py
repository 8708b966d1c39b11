"""Teaching sessions exported as LeRobotDataset v3.0 and read back: by this testbed, by LeRobot's
own loader (in a separate environment, DCOACH_LEROBOT_PYTHON), and trained from offline."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dcoach.datasets import Column, dataset_corrections, export_session, read_dataset, write_dataset
from dcoach.datasets.video import read_video, write_video
from dcoach.errors import DatasetError
from dcoach.session import SessionStore
from dcoach.session.record import SessionRecord
from tasks.replay import replay_dataset, replay_session
from tasks.teach import run_teaching_command
from tests.commands import run_here
from tests.lerobot_reading import needs_lerobot, read_with_lerobot

pytest.importorskip("av", reason="the datasets extra (PyAV) is in requirements.lock: make installs it")

# 5-second episodes: 0.2 minutes are 120 steps in episodes of 50, 50 and 20 (the last one cut short)
SESSION = ["--teacher", "sim", "--torch-threads", "1", "--quiet", "--minutes", "0.2", "--episode-seconds", "5"]
VIDEO = "observation.images.overhead"


def teach(directory: Path, *options: str) -> Path:
    run_teaching_command("reacher", [*SESSION, *options, "--session", str(directory)])
    return directory


# One worker runs this module (pytest -n 2 --dist loadgroup): the module fixture below is made once.
pytestmark = pytest.mark.xdist_group("test_datasets")


@pytest.fixture(scope="module")
def sessions(tmp_path_factory) -> dict[str, tuple[Path, Path]]:
    """name -> (session folder, its exported dataset): D-COACH (A) and HG-DAgger, simulated teacher."""
    root = tmp_path_factory.mktemp("datasets")
    made = {}
    for name, options in {"A": ("--variant", "A", "--seed", "3"), "hg-dagger": ("--variant", "hg-dagger", "--seed", "4")}.items():
        session = teach(root / f"session-{name}", *options)
        export_session(session, root / f"dataset-{name}")
        made[name] = (session, root / f"dataset-{name}")
    return made


def session_logs(session: Path) -> tuple[SessionRecord, dict[str, np.ndarray]]:
    store, state = SessionStore.open(session)
    return SessionRecord.from_state(state["record"]), store.corrections()


@pytest.mark.parametrize("name", ["A", "hg-dagger"])
def test_the_dataset_holds_the_sessions_steps_corrections_and_episodes(sessions, name):
    session, dataset = sessions[name]
    record, log = session_logs(session)
    frames = read_dataset(dataset)
    info = json.loads((dataset / "meta" / "info.json").read_text())
    assert info["codebase_version"] == "v3.0" and info["fps"] == 10 and info["total_frames"] == 120
    assert frames.episode_lengths == [50, 50, 20] and frames.frames == len(record.time)
    assert np.array_equal(frames.columns["episode_index"], record.episode)
    assert np.array_equal(frames.columns["frame_index"] + 1, record.episode_step)
    assert np.array_equal(frames.columns["next.done"], [step in (49, 99) for step in range(120)])  # the last is cut
    columns = frames.columns
    assert np.array_equal(columns["action"], np.asarray(record.action, dtype=np.float32))
    assert np.array_equal(columns["complementary_info.teacher_action"], np.asarray(record.teacher_action, np.float32))
    labelled = ~np.isnan(columns["complementary_info.label"]).any(axis=1)
    assert np.array_equal(np.flatnonzero(labelled), log["step"]) and labelled.sum() == sum(record.corrected)
    assert np.array_equal(columns["complementary_info.label"][labelled], log["label"])
    assert np.array_equal(columns["complementary_info.h"][labelled], log["h"])
    assert not columns["complementary_info.h"][~labelled].any()
    images = frames.images(VIDEO)
    assert images.shape == (120, 64, 64, 3) and np.array_equal(images[log["step"]], log["image"])  # lossless
    video = dataset / "videos" / VIDEO / "chunk-000" / "file-000.mp4"
    assert len(read_video(video)) == len(record.time)
    stats = json.loads((dataset / "meta" / "stats.json").read_text())
    assert stats["action"]["count"] == [120] and len(stats[VIDEO]["mean"]) == 3
    for convention in ("intervention", "complementary_info.is_intervention"):
        assert np.array_equal(columns[convention], record.intervention)
    takeovers = columns["intervention"]
    if name == "hg-dagger":  # a takeover: the teacher's action executed and learnt; the policy's kept beside it
        assert 0 < takeovers.sum() < 120 and np.array_equal(takeovers, labelled)
        assert np.array_equal(columns["complementary_info.label"][takeovers], columns["action"][takeovers])
        assert not np.allclose(columns["complementary_info.policy_action"][takeovers], columns["action"][takeovers])
    else:
        assert not takeovers.any()
        assert np.array_equal(columns["complementary_info.policy_action"], columns["action"])
    metadata = frames.metadata
    assert metadata["task"] == "reacher" and metadata["variant"] == name and metadata["seed"] in (3, 4)
    assert metadata["settings"]["env"]["episode_seconds"] == 5.0 and metadata["agent_steps"] == 120
    assert metadata["commit"] == SessionStore.open(session)[0].manifest["commit"] and metadata["commit"]


@needs_lerobot
@pytest.mark.parametrize("name", ["A", "hg-dagger"])
def test_lerobots_own_loader_reads_the_dataset_as_the_session_logged_it(sessions, name, tmp_path):
    session, dataset = sessions[name]
    record, log = session_logs(session)
    loaded = read_with_lerobot(dataset, tmp_path)
    assert int(loaded["meta.total_episodes"]) == 3 and list(loaded["meta.episode_lengths"]) == [50, 50, 20]
    assert np.array_equal(loaded["episode_index"], record.episode)
    images = np.round(loaded[VIDEO] * 255).astype(np.uint8).transpose(0, 2, 3, 1)  # its (N, C, H, W) in [0, 1]
    assert len(images) == len(record.time) and np.array_equal(images[log["step"]], log["image"])
    assert np.array_equal(loaded["action"], np.asarray(record.action, dtype=np.float32))
    assert np.array_equal(loaded["complementary_info.h"][log["step"]], log["h"])
    assert np.array_equal(loaded["complementary_info.label"][log["step"]], log["label"])
    assert np.array_equal(loaded["intervention"].reshape(-1), record.intervention)
    assert np.array_equal(loaded["complementary_info.is_intervention"].reshape(-1), record.intervention)
    assert str(loaded["task"][0]).startswith("reacher: ")


def test_a_dataset_trains_the_policy_the_sessions_own_replay_does(sessions, tmp_path):
    session, dataset = sessions["hg-dagger"]
    from_session = replay_session(session, out=tmp_path / "from-session", episodes=1)
    from_dataset = replay_dataset(dataset, out=tmp_path / "from-dataset", episodes=1)
    assert from_dataset["labels_from"] == "session" and from_dataset["corrections"] == from_session["corrections"]
    assert from_dataset["mean_cost"] == pytest.approx(from_session["mean_cost"], rel=1e-9, abs=1e-12)
    other = replay_dataset(dataset, variant="A", out=tmp_path / "into-A", episodes=1)  # another learner: another policy
    assert other["variant"] == "A" and other["mean_cost"] != from_dataset["mean_cost"]


def test_a_coach_session_on_states_goes_out_and_back_in_with_its_h(tmp_path):
    session = teach(tmp_path / "coach", "--variant", "coach", "--obs", "state", "--seed", "5")
    summary = export_session(session, tmp_path / "dataset")
    frames = read_dataset(tmp_path / "dataset")
    assert summary["video"] is None and not frames.image_keys and frames.columns["observation.state"].shape == (120, 7)
    from_session = replay_session(session, out=tmp_path / "from-session", episodes=1)
    from_dataset = replay_dataset(tmp_path / "dataset", out=tmp_path / "from-dataset", episodes=1)
    assert from_dataset["variant"] == "coach" and from_dataset["corrections"] == from_session["corrections"] > 0
    assert from_dataset["mean_cost"] == pytest.approx(from_session["mean_cost"], rel=1e-9, abs=1e-12)


def foreign_dataset(directory: Path, size: int = 64, action_size: int = 2, flags: bool = True) -> Path:
    """A dataset of another project's shape: an image, an action, an intervention flag, no h or labels."""
    rng = np.random.default_rng(0)
    frames = 30
    columns = {"action": Column(rng.uniform(-1, 1, (frames, action_size)).astype(np.float32)),
               "next.reward": Column(np.zeros(frames, dtype=np.float32))}
    if flags:
        columns["intervention"] = Column(np.arange(frames) % 3 == 0)
    write_dataset(directory, fps=10, episode_lengths=[20, 10], task="pick the red disc", columns=columns,
                  images={"observation.images.front": rng.integers(0, 256, (frames, size, size, 3), dtype=np.uint8)},
                  codec="av1")
    return directory


def test_a_dataset_from_elsewhere_trains_from_its_interventions_or_its_actions(tmp_path):
    flagged = replay_dataset(foreign_dataset(tmp_path / "flagged"), task="reacher", variant="C", episodes=1)
    assert flagged["labels_from"] == "interventions" and flagged["corrections"] == 10 and flagged["agent_steps"] == 30
    plain = replay_dataset(foreign_dataset(tmp_path / "plain", flags=False), task="reacher", variant="C", episodes=1)
    assert plain["labels_from"] == "actions" and plain["corrections"] == 30
    assert (tmp_path / "plain" / "replay-C" / "policy.pt").is_file()


@pytest.mark.parametrize("shape, message", [
    ({"size": 32}, "is 32x32x3, the task's policy sees 64x64x3"),
    ({"action_size": 3}, "its action has 3 dimensions, the task's 2"),
])
def test_a_dataset_that_does_not_fit_the_task_is_refused_saying_what_is_missing(tmp_path, shape, message):
    dataset = foreign_dataset(tmp_path / "other", **shape)
    with pytest.raises(DatasetError, match=message):
        replay_dataset(dataset, task="reacher", variant="C", episodes=1)
    with pytest.raises(DatasetError, match="say which task it teaches with --task"):
        replay_dataset(dataset, variant="C", episodes=1)
    frames = read_dataset(dataset)
    with pytest.raises(DatasetError, match="COACH learns from corrections h, and the dataset has none"):
        dataset_corrections(frames, (7,), frames.columns["action"].shape[1], "h")


def test_the_export_command_writes_once_and_refuses_to_overwrite(sessions, tmp_path, capsys):
    session, _ = sessions["A"]
    out = tmp_path / "dataset"
    first = run_here(capsys, "tasks.export", [str(session), "--out", str(out), "--video", "av1"])
    assert first.returncode == 0 and json.loads(first.stdout)["frames"] == 120
    again = run_here(capsys, "tasks.export", [str(session), "--out", str(out)])
    assert again.returncode == 2 and "holds a dataset already" in again.stderr
    assert run_here(capsys, "tasks.export", [str(session), "--out", str(out), "--force"]).returncode == 0
    into_session = run_here(capsys, "tasks.export", [str(session), "--out", str(session)])
    assert into_session.returncode == 2 and "holds a teaching session" in into_session.stderr


def test_a_session_saved_before_steps_kept_their_actions_is_refused(sessions, tmp_path):
    record, _ = session_logs(sessions["A"][0])
    old = {name: values for name, values in record.state_dict().items()
           if name not in ("action", "policy_action", "teacher_action", "h", "intervention", "agent_step")}
    assert not SessionRecord.from_state(old).has_step_actions and record.has_step_actions


def test_lossless_video_gives_back_every_pixel(tmp_path):
    frames = np.random.default_rng(1).integers(0, 256, (7, 16, 24, 3), dtype=np.uint8)
    assert write_video(tmp_path / "v.mp4", frames, fps=10) == 7
    assert np.array_equal(read_video(tmp_path / "v.mp4"), frames)


def test_rerun_reads_the_exported_folder_with_its_lerobot_loader(sessions, tmp_path):
    import rerun
    _, dataset = sessions["hg-dagger"]
    recording = rerun.RecordingStream("dcoach_dataset_test")
    recording.save(tmp_path / "dataset.rrd")
    recording.log_file_from_path(dataset)
    recording.disconnect()
    reader = rerun.chunk.RrdReader(tmp_path / "dataset.rrd")
    episodes = sorted(entry.recording_id for entry in reader.recordings() if entry.recording_id.startswith("episode_"))
    assert episodes == ["episode_0", "episode_1", "episode_2"]  # the loader makes a recording of each episode
    first = next(entry for entry in reader.recordings() if entry.recording_id == "episode_0")
    entities = set(reader.store(store=first).schema().entity_paths())
    assert {f"/{VIDEO}", "/action", "/complementary_info.h", "/complementary_info.label", "/next.cost"} <= entities


def test_image_stats_are_lerobots_per_channel_figures_in_0_1():
    from dcoach.datasets.writer import feature_stats
    frames = np.random.default_rng(2).integers(0, 256, (5, 8, 8, 3), dtype=np.uint8)
    stats, pixels = feature_stats(frames, image=True), frames.reshape(-1, 3) / 255.0
    assert np.array(stats["mean"]).shape == (3, 1, 1) and stats["count"] == [5]
    assert np.allclose(np.ravel(stats["mean"]), pixels.mean(axis=0))
    assert np.allclose(np.ravel(stats["std"]), pixels.std(axis=0))
    assert np.array_equal(np.ravel(stats["max"]), pixels.max(axis=0))


def test_images_kept_as_png_in_the_parquet_are_read_too(tmp_path):
    import io

    import pyarrow as pa
    import pyarrow.parquet as pq
    from PIL import Image
    dataset = foreign_dataset(tmp_path / "png")
    images = read_dataset(dataset).images("observation.images.front")
    data = dataset / "data" / "chunk-000" / "file-000.parquet"
    cells = []
    for image in images:
        stream = io.BytesIO()
        Image.fromarray(image).save(stream, format="PNG")
        cells.append({"bytes": stream.getvalue(), "path": None})
    table = pq.read_table(data).append_column("observation.image", pa.array(cells))
    pq.write_table(table, data)
    info = json.loads((dataset / "meta" / "info.json").read_text())
    info["features"]["observation.image"] = {"dtype": "image", "shape": [64, 64, 3], "names": None}
    (dataset / "meta" / "info.json").write_text(json.dumps(info))
    frames = read_dataset(dataset)
    assert np.array_equal(frames.images("observation.image"), images)
    with pytest.raises(DatasetError, match="the dataset has 2 .*choose one with --image-key"):
        dataset_corrections(frames, (64, 64, 3), 2, "labels")
