"""Smoke runs of the reacher command on a tiny budget, as a user runs it."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from commands import run_here
from dcoach import load_policy

ROOT = Path(__file__).resolve().parents[1]


def run(*args: str) -> subprocess.CompletedProcess:
    """python -m tasks.reacher ARGS in a process of its own, as a user runs it."""
    env = dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "tasks.reacher", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=300)


def reacher_here(capsys, *args: str, task: str = "reacher") -> subprocess.CompletedProcess:
    """python -m tasks.TASK ARGS run in this process, for its messages and exit status."""
    return run_here(capsys, f"tasks.{task}", args)


def test_the_default_reacher_command_runs_a_with_the_shift_and_writes_the_three_files(tmp_path):
    out = tmp_path / "run"
    result = run("--teacher", "sim", "--minutes", "0.1", "--progress-seconds", "3", "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert "cost" in result.stdout and "realtime x" in result.stdout
    assert ("[reacher A seed 0] ran: preset tuned, variant A, encoder frozen while the mean reconstruction error of "
            "the last 50 batch updates is below epsilon 0.005 (decided after every batch update), a batch update every "
            "step, batch images shifted by up to 4 pixels (DrQ)") in result.stdout
    summary = json.loads((out / "summary.json").read_text())
    for key in ("task", "variant", "seed", "minutes", "steps", "corrections", "final_cost", "teacher_cost",
                "home_cost", "wall_s", "realtime_factor"):
        assert key in summary, key
    assert summary["task"] == "reacher" and summary["variant"] == "A" and summary["steps"] == 60  # the tuned default
    assert 0 < summary["teacher_cost"] < summary["home_cost"] <= 1
    rows = (out / "costs.csv").read_text().splitlines()
    assert rows[0] == "time_s,cost,corrected,demonstration,frozen" and len(rows) == 61
    assert sum(int(row.split(",")[2]) for row in rows[1:]) == summary["corrections"]
    network, metadata = load_policy(out / "policy.pt", task="reacher")
    assert metadata["variant"] == "A" and network.obs_shape == (64, 64, 3)
    assert summary["settings"]["agent"]["random_shift"] == 4


@pytest.mark.parametrize("args, message", [
    (["--variant", "D"], "invalid choice: 'D' (choose from 'A', 'B', 'C', 'basic', 'coach', 'hg-dagger', 'bd-coach', "
                         "'clic')"),
    (["--minutes", "0"], "minutes must be a positive number"),
    (["--hz", "-5"], "control_hz must be a positive number"),
    (["--minutes", "abc"], "invalid float value"),
])
def test_invalid_arguments_exit_2_naming_what_is_allowed(args, message, capsys):
    result = reacher_here(capsys, "--teacher", "sim", *args)
    assert result.returncode == 2
    assert message in result.stderr


def test_unknown_teacher_is_refused(capsys):
    result = reacher_here(capsys, "--teacher", "wizard")
    assert result.returncode == 2 and "is not one of this task's teachers: sim, keyboard, policy:PATH" in result.stderr
    for teacher in ("policy:", "policy"):  # the reacher ships no teacher policy to default to
        result = reacher_here(capsys, "--teacher", teacher)
        assert result.returncode == 2 and "needs the path of a policy checkpoint" in result.stderr
        assert "this task ships none" in result.stderr


def test_the_learner_layer_imports_no_simulator():
    code = ("import sys, dcoach; from dcoach import DCoachAgent, CoachAgent, make_agent, load_policy, SimulatedTeacher; "
            "bad = [m for m in ('mujoco', 'mink', 'rerun', 'dm_control') if m in sys.modules]; print(bad)")
    result = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                            env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert result.stdout.strip() == "[]", result.stdout + result.stderr


def test_ctrl_c_stops_the_session_and_keeps_what_was_done(tmp_path):
    import signal
    import time
    out = tmp_path / "run"
    env = dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT))
    process = subprocess.Popen([sys.executable, "-m", "tasks.reacher", "--teacher", "sim", "--minutes", "30",
                                "--progress-seconds", "1", "--torch-threads", "1", "--out", str(out)],
                               cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # Wait for the first progress line: the session loop is running.
    first_line = process.stdout.readline()
    assert "cost" in first_line, first_line + process.stderr.read()
    time.sleep(0.5)
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    assert "stopped (SIGINT) after" in stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] is True and 10 <= summary["steps"] < 18000
    assert len((out / "costs.csv").read_text().splitlines()) == summary["steps"] + 1
    load_policy(out / "policy.pt", task="reacher")


def test_pusher_command_reports_success_rates(tmp_path):
    out = tmp_path / "push"
    env = dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT))
    # Half a minute: at least one 30-second episode has ended, by success or by time.
    result = subprocess.run([sys.executable, "-m", "tasks.pusher", "--teacher", "sim", "--minutes", "0.5",
                             "--quiet", "--torch-threads", "1", "--out", str(out)],
                            cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["task"] == "pusher" and summary["steps"] == 300
    assert summary["episodes_scored"] >= 1
    assert 0.0 <= summary["success_rate"] <= 1.0
    assert summary["teacher_success_rate"] >= 0.9
    assert summary["teacher_mean_success_seconds"] > 0
    assert summary["agent_config"]["error_magnitude"] == 0.1  # the pusher's own default (its expert's steps are short)
    assert summary["agent_config"]["network"]["centred_input"] is False  # and its own input (0.85 against 0.79)
    assert summary["agent_config"]["replay_interval"] == 10  # and the paper's b (0.85 against 0.80 at 5)
    network, _ = load_policy(out / "policy.pt", task="pusher")
    assert network.config.centred_input is False


def option_help(text: str, option: str) -> str:
    """The help of `option` in a --help text (its line and continuation lines), whitespace folded."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip().startswith(option + " ")
                 or line.strip() == option or line.strip().startswith(option + ","))
    block = [lines[start]]
    for line in lines[start + 1:]:
        if line.strip().startswith("-") or not line.startswith(" " * 10):
            break
        block.append(line)
    return " ".join(" ".join(block).split())


def test_help_shows_the_defaults_in_force_for_each_task(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "80")  # the width of a help that is not printed to a terminal
    helps = {task: reacher_here(capsys, "--help", task=task) for task in ("reacher", "pusher")}
    assert all(result.returncode == 0 for result in helps.values())
    helps = {task: result.stdout for task, result in helps.items()}
    assert option_help(helps["reacher"], "--error-magnitude").endswith("(default: 0.3)")
    assert option_help(helps["pusher"], "--error-magnitude").endswith("(default: 0.1)")
    assert option_help(helps["reacher"], "--[no-]centred-input").endswith("(default: True)")
    assert option_help(helps["pusher"], "--[no-]centred-input").endswith("(default: False)")
    # A short usage line, the options grouped by what they set, and where to read them in full.
    text = helps["reacher"]
    assert text.startswith("usage: python -m tasks.reacher --teacher sim|keyboard|policy:PATH [options]\n")
    titles = [line[:-1] for line in text.splitlines() if line and not line.startswith(" ") and line.endswith(":")]
    assert titles[1:] == ["session", "agent", "teacher", "environment", "task (reacher)", "device (--backend real)",
                          "recording"]
    assert "docs/options.md" in text and len(text.splitlines()) < 190  # a line or two an option
    assert all(len(option_help(text, option)) < 220 for option in ("--learning-rate", "--replay-interval", "--variant"))


def test_an_option_error_prints_one_usage_line_and_the_error(capsys):
    result = reacher_here(capsys, "--teacher", "sim", "--bogus")
    assert result.returncode == 2
    assert result.stderr.splitlines() == [
        "usage: python -m tasks.reacher --teacher sim|keyboard|policy:PATH [options]   (--help lists the options)",
        "python -m tasks.reacher: error: unrecognized arguments: --bogus"]


def test_docs_options_md_is_current():
    from tasks.options import options_markdown
    assert (ROOT / "docs" / "options.md").read_text() == options_markdown(), \
        "docs/options.md is stale: python -m tasks.options > docs/options.md"


def test_a_session_without_out_says_how_to_keep_its_files_and_one_with_out_where_they_are(tmp_path, capsys):
    fast = ["--teacher", "sim", "--minutes", "0.02", "--torch-threads", "1"]
    result = reacher_here(capsys, *fast)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().splitlines()[-1].startswith("nothing was saved: add --out DIR")
    quiet = reacher_here(capsys, *fast, "--quiet")
    assert quiet.returncode == 0 and "nothing was saved" not in quiet.stdout  # --quiet: the summary line only
    recording = tmp_path / "run.rrd"
    result = reacher_here(capsys, *fast, "--rerun", f"save:{recording}")
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().splitlines()[-1].startswith(f"only the recording {recording} was saved: add --out")
    assert recording.stat().st_size > 0
    result = reacher_here(capsys, *fast, "--quiet", "--out", str(tmp_path / "kept"))
    assert result.stdout.strip().splitlines()[-1] == f"wrote {tmp_path / 'kept'}/ (summary.json, costs.csv, policy.pt)"


def test_keyboard_teacher_without_a_window_or_terminal_is_refused(tmp_path, capsys, monkeypatch):
    import io
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setattr(sys, "stdin", io.StringIO())  # not a terminal, as /dev/null is not
    result = reacher_here(capsys, "--teacher", "keyboard", "--torch-threads", "1", "--session", str(tmp_path / "s"))
    assert result.returncode == 2
    assert "needs a window" in result.stderr and "or a terminal" in result.stderr
    assert not (tmp_path / "s").exists()  # nothing was created for a session that could not start


def test_a_bad_key_map_is_refused(tmp_path, capsys):
    bad = tmp_path / "keys.toml"
    bad.write_text("[keys]\nleft = [1, 0, 0]\n")
    result = reacher_here(capsys, "--teacher", "keyboard", "--key-map", str(bad))
    assert result.returncode == 2 and "corrects 3 action dimensions; this task has 2" in result.stderr
