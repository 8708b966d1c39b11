"""What a user is told: results not overwritten without a word, messages that say what happened
and what to do, and --help one line an option. Real folders and real command runs."""

import json
import os
import shlex
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from tasks.teach import main_for, run_teaching_command

ROOT = Path(__file__).resolve().parents[1]
FAST = ["--teacher", "sim", "--torch-threads", "1", "--quiet"]


def teach(capsys, *args: str) -> tuple[int, str, str]:
    """(exit status, stdout, stderr) of python -m tasks.reacher ARGS, run in this process."""
    status = 0
    try:
        main_for("reacher")([*FAST, *args])
    except SystemExit as stop:
        status = stop.code
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_out_refuses_an_earlier_run_unless_forced(tmp_path, capsys):
    out = tmp_path / "run"
    assert teach(capsys, "--minutes", "0.02", "--out", str(out))[0] == 0
    before = {path.name: path.read_bytes() for path in out.iterdir()}
    status, _, error = teach(capsys, "--minutes", "0.02", "--variant", "B", "--out", str(out))
    assert status == 2 and f"--out {out} already holds an earlier run" in error and "--force" in error
    assert {path.name: path.read_bytes() for path in out.iterdir()} == before  # nothing touched
    assert teach(capsys, "--minutes", "0.02", "--variant", "B", "--out", str(out), "--force")[0] == 0
    assert json.loads((out / "summary.json").read_text())["variant"] == "B"


def test_evaluate_refuses_an_earlier_evaluation_and_force_replaces_it_whole(tmp_path, capsys):
    from tasks.evaluate import main
    out = tmp_path / "evaluation"
    common = ["--task", "reacher", "--variants", "home", "--minutes", "0.05", "--workers", "1", "--out", str(out)]
    for session in ("home-0", "home-1"):  # what an earlier evaluation of two sessions left
        (out / "sessions" / session).mkdir(parents=True)
    summary = json.dumps({"sessions": 2})
    (out / "summary.json").write_text(summary)
    with pytest.raises(SystemExit) as stop:
        main([*common, "--sessions", "1"])
    error = capsys.readouterr().err
    assert stop.value.code == 2 and "already holds an earlier evaluation" in error and "--force" in error
    assert (out / "summary.json").read_text() == summary
    main([*common, "--sessions", "1", "--force"])
    assert sorted(path.name for path in (out / "sessions").iterdir()) == ["home-0"]  # no stale home-1
    assert json.loads((out / "summary.json").read_text())["sessions"] == 1
    assert "; 1 session a variant of" in capsys.readouterr().out


def test_the_resume_hint_keeps_the_minutes_and_a_finished_session_has_nothing_to_do(tmp_path, capsys):
    directory = tmp_path / "session"
    env = dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT))
    process = subprocess.Popen([sys.executable, "-m", "tasks.reacher", "--teacher", "sim", "--torch-threads", "1",
                                "--minutes", "0.25", "--progress-seconds", "0.5", "--session", str(directory)],
                               cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert "cost" in process.stdout.readline()  # the loop is running
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    hint = next(line for line in stderr.splitlines() if "continue with: " in line).split("continue with: ")[1]
    assert hint.endswith(f"--resume {directory} --minutes 0.25")
    summary = run_teaching_command("reacher", [*shlex.split(hint)[3:], "--quiet"])  # the hint, as given
    assert summary.steps == 150  # 0.25 minutes, not the 10 of --minutes' default
    state = (directory / "state.pt").read_bytes()
    capsys.readouterr()
    status, _, error = teach(capsys, "--minutes", "0.1", "--resume", str(directory))
    assert status == 2 and "holds 0.25 minutes of teacher time already" in error and "nothing to do" in error
    assert (directory / "state.pt").read_bytes() == state


def test_a_folder_as_a_policy_and_a_key_map_without_the_keyboard_are_refused(tmp_path, capsys):
    from tasks.evaluate import main
    with pytest.raises(SystemExit) as stop:
        main(["--task", "reacher", "--policy", str(tmp_path)])
    error = capsys.readouterr().err
    assert stop.value.code == 2 and f"{tmp_path} is a folder, not a file" in error
    assert str(tmp_path / "policy.pt") in error
    (tmp_path / "policy.pt").write_text("not read: --out is refused first")
    with pytest.raises(SystemExit) as stop:
        main(["--task", "reacher", "--policy", str(tmp_path / "policy.pt"), "--out", str(tmp_path / "out")])
    error = capsys.readouterr().err
    assert stop.value.code == 2 and "--policy prints its figures and writes no files" in error
    assert not (tmp_path / "out").exists()
    status, _, error = teach(capsys, "--minutes", "0.02", "--key-map", "diagonals")
    assert status == 2 and "--key-map sets the keys of --teacher keyboard" in error
    status, _, error = teach(capsys, "--minutes", "0.02", "--port", "/dev/ttyUSB0", "--bus-retries", "5")
    assert status == 2 and "--port, --bus-retries set the real arm's devices" in error and "--backend real" in error


def test_the_progress_line_shows_the_autoencoder_only_where_there_is_one(capsys):
    lines = {}
    for variant in ("A", "hg-dagger"):
        status, out, _ = teach(capsys, "--minutes", "0.05", "--variant", variant, "--no-quiet",
                               "--progress-seconds", "3")
        assert status == 0
        lines[variant] = [line for line in out.splitlines() if " min  " in line]
    assert lines["A"] and all("encoder" in line and "ae_error" in line for line in lines["A"])
    assert lines["hg-dagger"] and not any("encoder" in line or "ae_error" in line for line in lines["hg-dagger"])


def test_the_progress_line_shows_a_short_sessions_minutes_with_their_decimals(capsys):
    status, out, _ = teach(capsys, "--minutes", "0.05", "--no-quiet", "--progress-seconds", "1.5")
    assert status == 0
    elapsed = [line.split("] ")[1].split(" min")[0].strip() for line in out.splitlines() if " min  " in line]
    assert elapsed[0] == "0.03/0.05" and elapsed[-1] == "0.05/0.05"


def test_falling_behind_warnings_come_without_blank_lines(capsys):
    from dcoach.pacing import warn_on_stderr
    warn_on_stderr("falling behind real time: one")
    warn_on_stderr("falling behind real time: two")
    assert capsys.readouterr().err == "falling behind real time: one\nfalling behind real time: two\n"


HELP_COMMANDS = ("tasks.reacher", "tasks.pusher", "tasks.car_racing", "tasks.duckie", "tasks.evaluate", "tasks.sweep",
                 "tasks.replay", "tasks.export", "tasks.ablation", "tasks.emulate", "tasks.calibrate",
                 "benchmarks.ablation_study", "benchmarks.teacher_study", "benchmarks.car_study",
                 "benchmarks.default_study", "benchmarks.speed", "benchmarks.real_backend", "benchmarks.under_load",
                 "benchmarks.scene_errors", "benchmarks.reacher_learning", "benchmarks.car_expert",
                 "benchmarks.contacts", "benchmarks.rerun_overhead", "benchmarks.sweep_overhead",
                 "benchmarks.duckie_expert", "benchmarks.duckie_speed", "benchmarks.duckie_figures",
                 "benchmarks.duckie_metric", "benchmarks.duckie_errors", "benchmarks.duckie_saturation",
                 "benchmarks.claims_study",
                 "benchmarks.car_paper_study")
"""Every command in tasks/ and benchmarks/ with its own argparse command line."""


def help_of(command: str, monkeypatch, capsys) -> tuple[list[str], set[str]]:
    """The lines of `python -m COMMAND --help` at 100 columns and the titles of its option groups."""
    import argparse
    import importlib
    monkeypatch.setenv("COLUMNS", "100")
    monkeypatch.setattr(sys, "argv", [command, "--help"])
    parsers: list[argparse.ArgumentParser] = []
    format_help = argparse.ArgumentParser.format_help

    def recording_format_help(parser: argparse.ArgumentParser) -> str:
        parsers.append(parser)
        return format_help(parser)
    monkeypatch.setattr(argparse.ArgumentParser, "format_help", recording_format_help)
    with pytest.raises(SystemExit) as stop:
        importlib.import_module(command).main()
    assert stop.value.code == 0 and parsers
    return capsys.readouterr().out.splitlines(), {group.title for group in parsers[-1]._action_groups}


@pytest.mark.parametrize("command", HELP_COMMANDS)
def test_help_gives_each_option_one_line_at_100_columns(command, monkeypatch, capsys):
    lines, titles = help_of(command, monkeypatch, capsys)
    entries, wrapped, in_options = [], [], False
    for line in lines:
        if not line.strip():
            in_options = False  # a group ends with a blank line; the epilog may follow
        elif not line.startswith(" "):
            in_options = line.endswith(":") and line[:-1] in titles
        elif in_options and line.startswith("   "):
            wrapped.append(entries[-1] if entries else line)  # a continuation line of the entry above
        elif in_options:
            entries.append(line)
    assert entries and not wrapped
    assert all(len(line) <= 100 for line in entries)


@pytest.mark.parametrize("command", ("tasks.replay", "tasks.export", "tasks.emulate", "tasks.calibrate"))
def test_help_gives_the_description_once(command, monkeypatch, capsys):
    lines, _ = help_of(command, monkeypatch, capsys)
    summary = lines[2]
    assert summary and lines.count(summary) == 1
