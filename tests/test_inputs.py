"""Wrong inputs to the commands: each ends with the usage line and one line saying what was wrong
and what is allowed, exit status 2, no traceback, nothing made or changed. Most are refused
while the options are read, before anything starts, so the commands run in this process."""

import dataclasses
import io
import os
import signal
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from dcoach.arm.calibration import EXAMPLE_CALIBRATION, Calibration
from dcoach.arm.model import load_arm_model

ROOT = Path(__file__).resolve().parents[1]
ENV = dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT))


def refusal(main: Callable[[list[str]], None], argv: list[str], capsys) -> str:
    """Run a command's main on `argv`; assert it exits 2 with the usage line and one error line,
    and return that line."""
    with pytest.raises(SystemExit) as ended:
        main(argv)
    assert ended.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 2 and lines[0].startswith("usage: python -m "), err
    return lines[1]


def reacher(argv: list[str]) -> None:
    from tasks.reacher import main
    main(argv)


@pytest.mark.parametrize("argv, message", [
    (["--seed", "-5"], "seed must be an integer >= 0, got -5"),
    (["--obs-height", "100000"], "obs_height must lie in 8..480 px and obs_width in 8..640 px"),
    (["--obs-width", "4"], "obs_height must lie in 8..480 px and obs_width in 8..640 px"),
    (["--session", ""], "argument --session: needs a path, got an empty one (for the current folder, give '.')"),
    (["--out", ""], "argument --out: needs a path, got an empty one"),
    (["--resume", ""], "argument --resume: needs a path, got an empty one"),
    (["--bus-retries", "-1"], "argument --bus-retries: must be an integer >= 0, got -1"),
    (["--error-magnitude", "abc"], "argument --error-magnitude: expected a number or comma-separated numbers, "
                                   "got 'abc'"),
    (["--buffer-min-size", "5000"], "agent buffer_min_size (k, 5000) must be at most buffer_capacity (K, 1000)"),
    (["--negative-slope", "-1"], "negative_slope must be in [0, 1) (0: plain ReLUs), got -1.0"),
])
def test_a_teaching_option_out_of_its_range_is_refused(argv, message, capsys):
    assert message in refusal(reacher, ["--teacher", "sim", *argv], capsys)


def test_the_keyboard_window_without_a_display_is_refused_before_the_session(tmp_path, monkeypatch, capsys):
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER"):
        monkeypatch.delenv(name, raising=False)
    line = refusal(reacher, ["--teacher", "keyboard", "--keyboard", "window", "--session", str(tmp_path / "s")], capsys)
    assert "--keyboard window needs a display" in line and "use --keyboard terminal, or set DISPLAY" in line
    assert not (tmp_path / "s").exists()


def sweep(argv: list[str]) -> None:
    from tasks.sweep import main
    main(["--task", "reacher", *argv])


def replay(argv: list[str]) -> None:
    from tasks.replay import main
    main(argv)


@pytest.mark.parametrize("command, before", [(reacher, ["--teacher", "sim"]), (sweep, []), (replay, ["DIR"])])
def test_out_naming_an_existing_file_is_refused_and_the_file_kept(command, before, tmp_path, capsys):
    existing = tmp_path / "notes.txt"
    existing.write_text("keep me")
    line = refusal(command, [*before, "--out", str(existing)], capsys)
    assert f"argument --out: {existing} is a file, not a folder: give a folder" in line
    assert existing.read_text() == "keep me"


def test_sweep_refuses_no_workers_before_it_starts(tmp_path, capsys):
    line = refusal(sweep, ["--workers", "0", "--out", str(tmp_path / "sweep")], capsys)
    assert "--sessions, --workers and --minutes must be positive" in line and not (tmp_path / "sweep").exists()


def test_replay_refuses_a_negative_seed(capsys):
    assert "argument --seed: must be an integer >= 0, got -1" in refusal(replay, ["DIR", "--seed", "-1"], capsys)


@pytest.mark.parametrize("argv, message", [
    (["--executor", "ray:999.1.1.1:1"], "'999.1.1.1' is neither a host name nor an IP address; allowed: ray:auto or "
                                        "ray:HOST:PORT"),
    (["--executor", "ray:head:99999"], "not HOST:PORT with a port from 1 to 65535"),
    (["--executor", "ray:127.0.0.1:1"], "no Ray cluster answers there within 10 s (Connection refused)"),
])
def test_sweep_refuses_a_ray_address_it_cannot_use_without_waiting(argv, message, tmp_path, capsys):
    line = refusal(sweep, [*argv, "--out", str(tmp_path / "sweep")], capsys)
    assert line.startswith("python -m tasks.sweep: error: --executor ray:") and message in line
    assert not (tmp_path / "sweep").exists()


def emulate(argv: list[str]) -> None:
    from tasks.emulate import main
    main(argv)


@pytest.mark.parametrize("argv, message", [
    (["--bench", "--ids", "0", "300"],
     "argument --ids: must be a Dynamixel id from 0 to 252, the ids separated by spaces (1 2 3), got 300"),
    (["--bench", "--ids", "1", "1"], "argument --ids: each servo needs its own id, got 1 1"),
    (["--http-port", "80000"], "argument --http-port: must be a port from 0 to 65535 (0: any free one), got 80000"),
    (["--http-port", "-1"], "argument --http-port: must be a port from 0 to 65535 (0: any free one), got -1"),
    (["--fps", "-5"], "argument --fps: must be a number > 0, got -5"),
    (["--fps", "nan"], "argument --fps: must be a number > 0, got nan"),
    (["--late-seconds", "-1"], "argument --late-seconds: must be a number >= 0, got -1"),
    (["--seed", "-1"], "argument --seed: must be an integer >= 0, got -1"),
    (["--hand-speed", "0"], "argument --hand-speed: must be a number > 0, got 0"),
    (["--bench", "--hand"], "--hand moves the arm, and --bench has none"),
])
def test_emulate_refuses_values_out_of_range(argv, message, capsys):
    assert message in refusal(emulate, argv, capsys)


def calibrate(argv: list[str], stdin: io.StringIO | None = None) -> None:
    from tasks.calibrate import main
    main(argv, stdin=stdin)


@pytest.mark.parametrize("argv, message", [
    (["--ids", "1", "2", "300"], "argument --ids: must be a Dynamixel id from 0 to 252, got 300"),
    (["--ids", "1", "2", "2"], "argument --ids: each joint's servo needs its own id, got 1 2 2"),
    (["--baud", "12345"], "argument --baud: invalid choice: 12345"),
    (["--out", ""], "argument --out: needs a path, got an empty one"),
])
def test_calibrate_refuses_values_out_of_range(argv, message, tmp_path, capsys):
    assert message in refusal(calibrate, ["--port", "/dev/null", *argv], capsys)


def test_calibrate_refuses_an_out_that_is_a_folder(tmp_path, capsys):
    line = refusal(calibrate, ["--port", "/dev/null", "--out", str(tmp_path)], capsys)
    assert f"argument --out: {tmp_path} is a folder: give the file's name" in line


@pytest.mark.parametrize("study", ["ablation_study", "teacher_study", "car_study", "claims_study", "duckie_study", "methods_study",
                                   "car_paper_study"])
def test_a_study_report_with_nothing_finished_says_what_to_run(study, tmp_path, capsys):
    import importlib
    main = importlib.import_module(f"benchmarks.{study}").main
    (tmp_path / "empty").mkdir()
    for out in (tmp_path / "empty", tmp_path / "missing"):
        line = refusal(main, ["--out", str(out), "--report-only"], capsys)
        assert (f"--report-only: no session of this study has finished in {out} yet" in line
                and f"run the study first: python -m benchmarks.{study} --out {out}" in line)
    assert not (tmp_path / "missing").exists() and not any((tmp_path / "empty").iterdir())


# One worker runs this module (pytest -n 2 --dist loadgroup): the module fixture below is made once.
pytestmark = pytest.mark.xdist_group("test_inputs")


@pytest.fixture(scope="module")
def emulated_arm(tmp_path_factory):
    """`python -m tasks.emulate --hand`: (the process, its servo port, a calibration to read it
    with: the example's, with a reply timeout for a busy machine)."""
    like = tmp_path_factory.mktemp("like") / "like.toml"
    like.write_text(dataclasses.replace(Calibration.load(EXAMPLE_CALIBRATION), reply_timeout=0.2).to_toml())
    # Few camera frames: nothing here looks, and rendering them slows the servos' replies.
    process = subprocess.Popen([sys.executable, "-m", "tasks.emulate", "--hand", "--hand-speed", "8", "--fps", "2"],
                               cwd=ROOT, env=ENV, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    try:
        first = process.stdout.readline()
        assert "servos on " in first, process.stderr.read()
        port = first.split("servos on ")[1].split(",")[0]
        while not (line := process.stdout.readline()).startswith("hand: type 'sweep JOINT'"):
            assert line, process.stderr.read()  # the emulator ended: say why rather than wait for ever
        yield process, port, like
    finally:
        process.send_signal(signal.SIGINT)
        process.wait(timeout=60)


def test_calibrate_asks_again_for_a_joint_that_hardly_moved_and_ends_cleanly_when_input_ends(emulated_arm, tmp_path,
                                                                                             capsys):
    _, port, like = emulated_arm
    out = tmp_path / "arm.toml"
    with pytest.raises(SystemExit) as ended:
        # Enter without moving a joint, then the input ends.
        calibrate(["--port", port, "--like", str(like), "--out", str(out)], stdin=io.StringIO("\n"))
    captured = capsys.readouterr()
    assert ended.value.code == 2 and "Traceback" not in captured.err
    assert "the base_yaw joint hardly moved" in captured.out and "press Enter again" in captured.out
    assert captured.out.count("Move the base_yaw joint") == 2  # asked again
    assert captured.err.strip().splitlines()[1].startswith(
        "python -m tasks.calibrate: error: the base_yaw joint hardly moved (ticks ")
    assert "nothing was written" in captured.err and not out.exists()


def test_the_emulated_arm_calibrates_end_to_end_moved_by_its_hand(emulated_arm, tmp_path):
    emulator, port, like = emulated_arm
    out = tmp_path / "arm.toml"
    process = subprocess.Popen([sys.executable, "-m", "tasks.calibrate", "--port", port, "--like", str(like), "--out",
                                str(out)], cwd=ROOT,
                               env=ENV, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)
    try:
        for move in ("sweep base_yaw", "sweep shoulder", "sweep elbow", "home"):
            while not (prompt := process.stdout.readline()).endswith("press Enter\n"):
                assert prompt, process.stderr.read()
            print(move, file=emulator.stdin, flush=True)  # the user's hand, in the emulator's terminal
            reply = emulator.stdout.readline()
            assert reply.startswith(("hand: swept", "hand: the arm is in its home pose")), reply
            print(file=process.stdin, flush=True)  # then Enter in the calibration's
        stdout, stderr = process.communicate(timeout=120)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 0, stderr
    assert f"wrote {out}" in stdout
    calibration, example = Calibration.load(out), Calibration.load(EXAMPLE_CALIBRATION)
    for joint, expected, (low, high) in zip(calibration.joints, example.joints, load_arm_model().jnt_range):
        assert (joint.id, joint.direction) == (expected.id, expected.direction)
        assert abs(joint.zero - expected.zero) <= 1  # the hand put it exactly at home
        assert joint.min == pytest.approx(low + 0.05, abs=0.005) and joint.max == pytest.approx(high - 0.05, abs=0.005)


def test_ddpgs_held_out_options_are_checked_before_anything_runs(tmp_path, capsys):
    from tasks.evaluate import main as evaluate
    with pytest.raises(SystemExit) as ended:
        evaluate(["--task", "reacher", "--variants", "ddpg", "--sessions", "1", "--minutes", "0.1",
                  "--out", str(tmp_path / "e"), "--", "--held-out-episodes", "1", "--held-out-every", "-1"])
    err = capsys.readouterr().err
    assert ended.value.code == 2 and "Traceback" not in err
    assert "bad session options after '--' for ddpg" in err and "held_out_every must be a number of minutes >= 0" in err
    assert not (tmp_path / "e").exists()
