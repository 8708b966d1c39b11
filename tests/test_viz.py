"""rerun recordings: record a short session to a file and read it back with rerun's own reader."""

import csv
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from commands import refuse_viewer_servers, run_here
from sockets import listening_addresses

ROOT = Path(__file__).resolve().parents[1]
STEPS = 120  # 0.2 simulated minutes at 10 Hz


# One worker runs this module (pytest -n 2 --dist loadgroup): the module fixture below is made once.
pytestmark = pytest.mark.xdist_group("test_viz")


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    folder = tmp_path_factory.mktemp("recorded")
    from tasks.reacher import main
    main(["--teacher", "sim", "--variant", "A", "--minutes", "0.2", "--quiet", "--torch-threads", "1",
          "--out", str(folder / "out"),
          "--rerun", f"save:{folder / 'session.rrd'}"])
    import rerun.chunk
    reader = rerun.chunk.RrdReader(folder / "session.rrd")
    columns: dict[str, dict[str, list]] = {}
    for chunk in reader.store().stream():
        batch = chunk.to_record_batch()
        entity = columns.setdefault(chunk.entity_path, {})
        for name in batch.schema.names:
            if name in ("step", "sim_time") or ":" in name:
                entity.setdefault(name, []).extend(batch.column(name).to_pylist())
    with open(folder / "out" / "costs.csv") as stream:
        rows = list(csv.DictReader(stream))
    return reader, columns, rows


def series(columns, entity: str) -> tuple[np.ndarray, list]:
    data = columns[entity]
    values = next(v for k, v in data.items() if k.endswith("Scalars:scalars") or k.endswith("TextLog:text"))
    steps = np.asarray(data["step"])
    order = np.argsort(steps, kind="stable")
    return steps[order], [values[i] for i in order]


def test_the_recording_holds_every_entity(recorded):
    reader, columns, _ = recorded
    entities = set(reader.store().schema().entity_paths())
    expected = {"/camera/full", "/policy/input", "/policy/reconstruction", "/world/target", "/world/ee_path",
                "/action/x", "/action/y", "/action/label_x", "/action/label_y", "/feedback/h",
                "/feedback/events", "/metrics/cost", "/metrics/ae_error", "/metrics/corrections",
                "/metrics/encoder_frozen", "/world/scene/world/boxes", "/world/scene/arm_upper_arm",
                "/world/scene/arm_upper_arm/capsules", "/world/scene/arm_forearm/spheres",
                "/world/scene/object/cylinders"}
    assert expected <= entities, expected - entities
    assert reader.blueprints(), "a default blueprint is stored with the recording"


def test_every_step_is_logged_with_the_session_costs(recorded):
    _, columns, rows = recorded
    steps, costs = series(columns, "/metrics/cost")
    assert steps.tolist() == list(range(STEPS)) and len(rows) == STEPS
    np.testing.assert_allclose([c[0] for c in costs], [float(r["cost"]) for r in rows], atol=1e-6)
    input_steps = sorted(columns["/policy/input"]["step"])
    assert input_steps == list(range(STEPS))
    # Full frames at the lower rate: every 10th step.
    assert sorted(columns["/camera/full"]["step"]) == list(range(0, STEPS, 10))


def test_corrections_appear_as_events_at_their_steps(recorded):
    _, columns, rows = recorded
    corrected_steps = [i for i, row in enumerate(rows) if row["corrected"] == "1"]
    assert 0 < len(corrected_steps) < STEPS
    event_steps, texts = series(columns, "/feedback/events")
    assert event_steps.tolist() == corrected_steps
    assert texts[0][0].startswith(f"step {corrected_steps[0]}: h = ")
    h_steps, h_values = series(columns, "/feedback/h")
    nonzero = [int(s) for s, h in zip(h_steps, h_values) if any(h)]
    assert nonzero == corrected_steps


def test_running_without_rerun_imports_no_rerun_module():
    code = ("import sys; from tasks.reacher import main; "
            "main(['--teacher', 'sim', '--minutes', '0.02', '--quiet']); "
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'rerun'))")
    result = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                            env=dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT)), timeout=300)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().splitlines()[-1] == "[]"


@pytest.mark.parametrize("target, message", [("save:run.txt", "ending in .rrd"), ("cloud", "allowed: save:PATH.rrd, spawn, serve"),
                                             ("save:/proc/x.rrd", "cannot be written")])
def test_bad_rerun_targets_exit_2(target, message, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # where run.txt would be written
    refuse_viewer_servers(monkeypatch)
    result = run_here(capsys, "tasks.reacher", ["--teacher", "sim", "--minutes", "0.02", "--rerun", target])
    assert result.returncode == 2 and message in result.stderr
    assert not any(tmp_path.iterdir())


def test_body_poses_follow_the_arm(recorded):
    """The forearm's logged translation at the last step is where the session left it: near
    the end effector (within the forearm's length) and above the table."""
    _, columns, _ = recorded
    data = columns["/world/scene/arm_forearm"]
    translations = next(v for k, v in data.items() if k.endswith("translation"))
    quaternions = next(v for k, v in data.items() if k.endswith("quaternion"))
    assert len(translations) == STEPS
    assert all(0.05 < t[0][2] < 0.3 for t in translations)
    assert all(abs(np.linalg.norm(q[0]) - 1) < 1e-6 for q in quaternions)


def test_a_served_session_listens_on_loopback_only_and_its_viewer_answers():
    """...and Ctrl-C ends it with its server: nothing it started is left running (`started` kills
    whatever is, should the test fail half way)."""
    import ipaddress
    import signal
    import urllib.request
    from processes import started, tree, wait_until_ended
    with started([sys.executable, "-m", "tasks.reacher", "--teacher", "sim", "--minutes", "0.1", "--quiet",
                  "--torch-threads", "1", "--rerun", "serve"], cwd=ROOT, text=True, stdout=subprocess.PIPE,
                 stderr=subprocess.PIPE, env=dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT))) as (session, seen):
        lines = []
        for line in session.stdout:  # the session runs, then keeps serving until Ctrl-C
            lines.append(line)
            if "still serving the recording" in line:
                break
        url = next(line.split("web viewer at ")[1].split()[0] for line in lines if "web viewer at" in line)
        assert url.startswith("http://127.0.0.1:") and "renderer=webgl" in url
        listening = listening_addresses(session.pid)
        assert len(listening) >= 2, listening  # the gRPC proxy and the web viewer
        assert all(ipaddress.ip_address(address).is_loopback for address, _ in listening), listening
        with urllib.request.urlopen(url, timeout=30) as page:
            assert page.status == 200 and b"<html" in page.read(4096).lower()
        seen |= tree(session.pid)
        session.send_signal(signal.SIGINT)
        _, stderr = session.communicate(timeout=60)
        assert session.returncode == 0, stderr
        assert seen and not wait_until_ended(seen), "the rerun server outlived the session"


def test_a_bind_address_that_is_not_an_ip_is_refused(capsys, monkeypatch):
    refuse_viewer_servers(monkeypatch)
    result = run_here(capsys, "tasks.reacher", ["--teacher", "sim", "--minutes", "0.02", "--rerun", "serve",
                                                "--rerun-bind", "everywhere"])
    assert result.returncode == 2 and "--rerun-bind must be an IP address" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 2  # one usage line and the error


def test_the_full_frame_and_its_markers_share_their_time_stamps(recorded):
    """The viewer shows the latest frame with the latest markers: they line up only when both are
    logged at the same steps and simulated times."""
    _, columns, _ = recorded

    def stamps(entity: str) -> list[tuple[int, object]]:
        return sorted(zip(columns[entity]["step"], columns[entity]["sim_time"]))
    frame = stamps("/camera/full")
    assert len(frame) == STEPS // 10
    assert stamps("/camera/full/ee") == frame
    assert stamps("/camera/full/object") == frame


def test_the_recording_is_compact_as_written(recorded, tmp_path):
    """rerun's own check: no 'may be unoptimized' warning (many small chunks), and the file verifies."""
    reader, _, _ = recorded
    rrd = Path(reader.path)
    rerun_cli = Path(sys.executable).parent / "rerun"
    stats = subprocess.run([str(rerun_cli), "rrd", "stats", str(rrd)], capture_output=True, text=True, timeout=120,
                           env=dict(os.environ, RERUN_ANALYTICS="false"))
    assert stats.returncode == 0, stats.stderr
    output = stats.stdout + stats.stderr
    assert "unoptimized" not in output, output[-600:]
    # A short session is never flagged (too few chunks to matter), so compare with the floor too:
    # sending every 20 steps gave 6x the floor here, and 32x (flagged) over a minute.
    import re
    floor = int(re.search(r"theoretical lower bound:\s*([\d ]+) chunks", output).group(1).replace(" ", ""))
    effective = int(re.search(r"effective:\s*([\d ]+) chunks", output).group(1).replace(" ", ""))
    assert effective <= 1.5 * floor, output[-600:]
    verify = subprocess.run([str(rerun_cli), "rrd", "verify", str(rrd)], capture_output=True, text=True, timeout=120)
    assert verify.returncode == 0, verify.stdout + verify.stderr


def test_the_corrections_log_gives_labels_to_three_decimals(recorded):
    import re
    _, columns, _ = recorded
    _, texts = series(columns, "/feedback/events")
    for (text,) in texts:
        assert re.fullmatch(r"step \d+: h = \[(?:[+-]1|0)(?:, (?:[+-]1|0))*\], "
                            r"label = \[[+-]\d\.\d{3}(?:, [+-]\d\.\d{3})*\]", text), text


def test_a_file_buffer_sends_an_entity_once_it_fills_a_chunk():
    from dcoach.viz.recorder import SeriesBuffer

    class Sent:
        def __init__(self):
            self.calls: list[tuple[str, int]] = []

        def send_columns(self, entity, indexes, columns):
            self.calls.append((entity, len(indexes[0].as_arrow_array())))
    sent = Sent()
    buffer = SeriesBuffer(sent, chunk_bytes=10 * (16 + 8))  # ten scalar rows a chunk
    for step in range(25):
        buffer.add("scalars", "a", step, 0.1 * step, float(step))
        buffer.add("scalars", "b", step, 0.1 * step, float(step))
    assert sent.calls == [("a", 10), ("b", 10), ("a", 10), ("b", 10)]
    buffer.flush()
    assert sent.calls[4:] == [("a", 5), ("b", 5)]


def test_the_blueprint_plots_each_quantity_on_its_own_axis():
    """h (+-1) and the corrections per second (0-10) in separate plots, and no legend drawn over a plot."""
    import rerun.blueprint as rrb
    from dcoach.viz.recorder import default_blueprint

    def views(container) -> list:
        found = []
        for item in container.contents:
            found.extend(views(item) if isinstance(item, rrb.Container) else [item])
        return found
    plots = [view for view in views(default_blueprint(("x", "y")).root_container)
             if isinstance(view, rrb.TimeSeriesView)]
    contents = [view.contents if isinstance(view.contents, str) else tuple(view.contents) for view in plots]
    assert "feedback/h" in contents and "feedback/rate" in contents, contents
    assert len(set(contents)) == len(contents)
    assert all(view.name for view in plots)  # the title names the series, in place of a legend


def test_a_save_path_is_checked_without_creating_folders(tmp_path):
    from dcoach.errors import ConfigError
    from dcoach.viz import parse_rerun_target
    missing = tmp_path / "no" / "such" / "folder" / "x.rrd"
    with pytest.raises(ConfigError, match="does not exist"):
        parse_rerun_target(f"save:{missing}")
    assert not (tmp_path / "no").exists()
    with pytest.raises(ConfigError, match="cannot be written"):
        parse_rerun_target("save:/proc/x.rrd")
    good = tmp_path / "x.rrd"
    assert parse_rerun_target(f"save:{good}").path == good and not good.exists()  # the probe leaves nothing
