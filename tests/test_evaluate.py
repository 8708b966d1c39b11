"""The evaluation script on a tiny budget: files, figures, held-out policy runs, and bad input."""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from commands import run_here

ROOT = Path(__file__).resolve().parents[1]


def evaluate(*args: str) -> subprocess.CompletedProcess:
    """python -m tasks.evaluate ARGS in a process of its own (for the evaluation of sessions)."""
    env = dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "tasks.evaluate", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=600)


def evaluate_here(capsys, *args: str) -> subprocess.CompletedProcess:
    """python -m tasks.evaluate ARGS run in this process (its options checked, a policy scored)."""
    return run_here(capsys, "tasks.evaluate", args)


# One worker runs this module (pytest -n 2 --dist loadgroup): the module fixture below is made once.
pytestmark = pytest.mark.xdist_group("test_evaluate")


@pytest.fixture(scope="module")
def evaluation(tmp_path_factory):
    out = tmp_path_factory.mktemp("evaluation")
    result = evaluate("--task", "reacher", "--variants", "A", "C", "coach", "hg-dagger", "ddpg", "teacher", "home",
                      "--sessions", "2", "--minutes", "0.25",
                      "--workers", "2", "--out", str(out), "--", "--error-magnitude", "0.4", "--held-out-episodes", "1")
    assert result.returncode == 0, result.stderr
    return out, result


def test_writes_curves_summary_and_plot(evaluation):
    out, result = evaluation
    assert "14/14 sessions" in result.stdout
    # A short table for a person, then where the files are; the figures in full are in summary.json.
    table = result.stdout.split("14/14 sessions")[1].split("\n", 1)[1].strip().splitlines()
    assert table[0].split()[:4] == ["variant", "final", "cost", "central"] and len(table) <= 11
    assert table[0].split()[-1] == "held-out"  # the policies alone, where the sessions scored them
    assert [line.split()[0] for line in table[1:8]] == ["A", "C", "coach", "hg-dagger", "ddpg", "teacher", "home"]
    assert table[-1].startswith(f"wrote {out / 'summary.json'}")
    with open(out / "curves.csv") as stream:
        rows = list(csv.DictReader(stream))
    assert set(rows[0]) == {"variant", "session", "time_s", "cost"}
    sessions = {(r["variant"], r["session"]) for r in rows}
    assert sessions == {(v, i) for v in ("A", "C", "coach", "hg-dagger", "ddpg", "teacher", "home") for i in ("0", "1")}
    assert sum(1 for r in rows if (r["variant"], r["session"]) == ("A", "0")) == 15  # one row a second
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary["variants"]) == ["A", "C", "coach", "hg-dagger", "ddpg", "teacher", "home"]
    held_out = summary["variants"]["hg-dagger"]["held_out_cost"]
    assert held_out["low"] <= held_out["median"] <= held_out["high"]
    assert "held_out_cost" in summary["variants"]["ddpg"]  # its actor alone, as the options after '--' ask
    assert "held_out_cost" not in summary["variants"]["teacher"]  # the references do not learn
    effort = summary["variants"]["teacher"]["teacher_minutes_to"]
    assert set(effort) == {"3x_teacher", "2x_teacher", "1.5x_teacher"}
    assert effort["2x_teacher"]["sessions_reaching"] == 2  # the teacher itself is at 1x from the start
    coach0 = json.loads((out / "sessions" / "coach-0" / "summary.json").read_text())
    a0 = json.loads((out / "sessions" / "A-0" / "summary.json").read_text())
    assert coach0["obs"] == "state" and a0["obs"] == "image"
    assert coach0["teacher_cost"] == pytest.approx(a0["teacher_cost"])  # the same episodes, seen otherwise
    # The reference variants reproduce the sessions' own teacher and home levels.
    assert summary["variants"]["teacher"]["final_cost"]["median"] == pytest.approx(summary["teacher_cost"]["median"])
    assert summary["variants"]["home"]["final_cost"]["median"] == pytest.approx(summary["home_cost"]["median"])
    assert summary["variants"]["ddpg"]["corrections"]["median"] == 0
    final = summary["variants"]["A"]["final_cost"]
    assert final["low"] <= final["median"] <= final["high"]
    assert summary["teacher_cost"]["median"] < summary["home_cost"]["median"]
    assert (out / "curves.png").stat().st_size > 10_000
    # Session i of every variant shares its seed: the same episodes, so the references agree.
    a0 = json.loads((out / "sessions" / "A-0" / "summary.json").read_text())
    c0 = json.loads((out / "sessions" / "C-0" / "summary.json").read_text())
    d0 = json.loads((out / "sessions" / "ddpg-0" / "summary.json").read_text())
    assert a0["teacher_cost"] == c0["teacher_cost"] == d0["teacher_cost"] and a0["seed"] == d0["seed"] == 0
    # The options after '--' reached every taught session, and the summary says what was evaluated.
    assert a0["agent_config"]["error_magnitude"] == c0["agent_config"]["error_magnitude"] == 0.4
    assert summary["session_options"] == ["--error-magnitude", "0.4", "--held-out-episodes", "1"]


def test_a_saved_policy_is_evaluated_on_held_out_episodes(evaluation, capsys):
    out, _ = evaluation
    result = evaluate_here(capsys, "--task", "reacher", "--policy", str(out / "sessions" / "A-0" / "policy.pt"),
                      "--episodes", "1", "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["episodes"] == 1 and 0 < report["mean_cost"] < 1 and report["variant"] == "A"
    # The environment's options after '--' set the scene it is evaluated in.
    cluttered = evaluate_here(capsys, "--task", "reacher", "--policy", str(out / "sessions" / "A-0" / "policy.pt"),
                         "--episodes", "1", "--json", "--", "--scene", "cluttered")
    assert cluttered.returncode == 0, cluttered.stderr
    report_cluttered = json.loads(cluttered.stdout)
    assert report_cluttered["session_options"] == ["--scene", "cluttered"] and report["session_options"] == []
    assert report_cluttered["mean_cost"] != report["mean_cost"]


def test_a_saved_coach_policy_is_evaluated_on_the_state(evaluation, capsys):
    out, _ = evaluation
    result = evaluate_here(capsys, "--task", "reacher", "--policy", str(out / "sessions" / "coach-0" / "policy.pt"),
                      "--episodes", "1")
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith(f"{out / 'sessions' / 'coach-0' / 'policy.pt'}: mean cost ")
    result = evaluate_here(capsys, "--task", "reacher", "--policy", str(out / "sessions" / "coach-0" / "policy.pt"),
                      "--episodes", "1", "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["kind"] == "coach-rbf" and report["variant"] == "coach" and 0 < report["mean_cost"] < 1


@pytest.mark.parametrize("args, message", [
    (["--task", "stacker", "--out", "x"], "unknown task 'stacker'; allowed: reacher, pusher"),
    (["--task", "reacher", "--variants", "A", "Z", "--out", "x"], "unknown variant(s) Z; allowed: A, B, C, basic, coach, hg-dagger, bd-coach, clic, ddpg, teacher, home"),
    (["--task", "reacher", "--policy", "missing.pt"], "does not exist"),
    (["--task", "reacher", "--variants", "basic", "--minutes", "2", "--demonstration-minutes", "2", "--out", "x"],
     "must lie between 0 and --minutes 2"),
    (["--task", "reacher", "--out", "x", "--", "--seed", "3"], "--seed are set by the evaluation itself"),
    (["--task", "reacher", "--out", "x", "--", "--bogus"], "unrecognized arguments: --bogus"),
    (["--task", "reacher", "--out", "x", "--", "--error-magnitude", "0"], "error_magnitude must be > 0"),
    (["--task", "reacher", "--variants", "A", "--out", "x", "--", "--obs", "state"],
     "not valid for variant A: variant A trains an image autoencoder"),
])
def test_bad_input_exits_2_with_a_clear_message(args, message, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # where the relative paths (x, missing.pt) would be
    result = evaluate_here(capsys, *args)
    assert result.returncode == 2 and message in result.stderr, result.stderr
    assert not any(tmp_path.iterdir())  # refused before anything was made


def test_corrupt_and_foreign_checkpoints_exit_2(evaluation, tmp_path, capsys):
    out, _ = evaluation
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"\x00garbage")
    result = evaluate_here(capsys, "--task", "reacher", "--policy", str(junk))
    assert result.returncode == 2 and "corrupt" in result.stderr
    result = evaluate_here(capsys, "--task", "pusher", "--policy", str(out / "sessions" / "A-0" / "policy.pt"))
    assert result.returncode == 2 and "'reacher', not 'pusher'" in result.stderr


def test_an_interrupted_evaluation_finishes_only_the_missing_sessions(tmp_path, capsys):
    """A folder with one of two sessions done (as a kill between them leaves it) runs the other
    alone; the same folder with other settings is refused, naming them, and --force starts afresh."""
    out = tmp_path / "evaluation"
    common = ["--task", "reacher", "--variants", "home", "--sessions", "2", "--workers", "1", "--out", str(out)]
    assert evaluate_here(capsys, *common, "--minutes", "0.05").returncode == 0
    done = (out / "results" / "home-0.json").read_bytes()
    (out / "results" / "home-1.json").unlink()  # the second session never ended
    (out / "summary.json").unlink()
    result = evaluate_here(capsys, *common, "--minutes", "0.05")
    assert result.returncode == 0, result.stderr
    assert "1 of 2 sessions done already, 1 to run" in result.stdout and "1/1 sessions" in result.stdout
    assert (out / "results" / "home-0.json").read_bytes() == done  # not run again
    with open(out / "curves.csv") as stream:  # the figures are of both sessions
        assert {row["session"] for row in csv.DictReader(stream)} == {"0", "1"}
    refused = evaluate_here(capsys, *common, "--minutes", "0.1")
    assert refused.returncode == 2 and "holds another evaluation; minutes: the folder has 0.05, this command 0.1" \
        in refused.stderr and "--force" in refused.stderr
    afresh = evaluate_here(capsys, *common, "--minutes", "0.1", "--force")
    assert afresh.returncode == 0 and "done already" not in afresh.stdout
    assert json.loads((out / "evaluation.json").read_text())["minutes"] == 0.1


def test_trailing_mean_and_minutes_to_95_percent():
    import numpy as np

    from dcoach.evaluation.metrics import minutes_to_95, trailing_mean
    np.testing.assert_allclose(trailing_mean(np.array([1.0, 3.0, 5.0, 7.0]), 2), [1.0, 2.0, 4.0, 6.0])
    seconds = np.arange(1, 601)
    costs = np.where(seconds < 120, 0.2, 0.02)  # drops at 2 minutes from home 0.2 to 0.02
    # The 30-s running mean passes 95% of the improvement 29 s after the drop.
    assert minutes_to_95(seconds, costs, home=0.2, final=0.02) == pytest.approx((120 + 28) / 60)
    assert minutes_to_95(seconds, costs, home=0.01, final=0.02) is None


def test_minutes_to_a_cost_level_and_curves_that_start_after_a_demonstration(tmp_path):
    import numpy as np

    from dcoach.evaluation.metrics import effort_figures, minutes_to_level, per_second
    seconds = np.arange(1, 601)
    costs = np.where(seconds < 240, 0.1, 0.01)
    # The 30-s running mean is at or below 0.02 once 27 of its 30 seconds are after the drop.
    assert minutes_to_level(seconds, costs, 0.02) == pytest.approx((240 + 26) / 60)
    assert minutes_to_level(seconds, costs, 0.001) is None
    figures = effort_figures([1.0, 2.0, None])
    assert figures["median"] == 2.0 and figures["high"] is None and figures["sessions_reaching"] == 2
    assert effort_figures([None, None, 1.0])["median"] is None
    csv_file = tmp_path / "costs.csv"
    rows = ["time_s,cost,corrected,demonstration"] + [f"{0.5 * (i + 1):.3f},{i},0,{int(i < 4)}" for i in range(8)]
    csv_file.write_text("\n".join(rows) + "\n")
    seconds, means = per_second(csv_file)
    assert seconds.tolist() == [3, 4] and means.tolist() == [4.5, 6.5]  # teacher time kept, demonstration left out


def test_a_session_its_record_cannot_make_fails_the_job_instead_of_hanging_the_pool(tmp_path):
    import dataclasses
    from dcoach.session.settings import UserLayer, resolve_settings
    from dcoach.registry import task_spec
    from tasks.jobs import SessionJob, run_session_job
    settings = resolve_settings(task_spec("reacher"), UserLayer({"SessionConfig.minutes": 0.01,
                                                                  "AgentConfig.variant": "A"}))
    refused = dataclasses.replace(settings, env=dataclasses.replace(settings.env, obs="state"))  # A needs images
    with pytest.raises(RuntimeError, match="the A session of seed 3 cannot be made: variant A trains an image"):
        run_session_job(SessionJob("reacher", "A", 3, 0.01, tmp_path / "A-0", refused.to_dict()))
    assert not (tmp_path / "A-0").exists()


def live_children(pid: int) -> list[int]:
    """The processes `pid` has started that are still running (zombies count as ended)."""
    path = Path(f"/proc/{pid}/task/{pid}/children")
    return [int(child) for child in path.read_text().split()] if path.exists() else []


def running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="reads the process tree from /proc")
@pytest.mark.parametrize("name, to_group, status", [("SIGTERM", False, 143), ("SIGINT", True, 130)])
def test_a_signal_stops_the_evaluation_and_its_workers(tmp_path, name, to_group, status):
    """SIGTERM to the script alone (a job scheduler), Ctrl-C to its process group (a terminal),
    while one worker runs a session and the other, its job done, waits for another."""
    env = dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT))
    process = subprocess.Popen([sys.executable, "-m", "tasks.evaluate", "--task", "reacher", "--variants", "home", "A",
                                "--sessions", "1", "--minutes", "1", "--workers", "2", "--out", str(tmp_path)],
                               cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
    deadline = time.monotonic() + 120
    while not (tmp_path / "sessions" / "home-0" / "summary.json").exists() and time.monotonic() < deadline:
        time.sleep(0.2)
    workers = [child for child in live_children(process.pid)  # not spawn's resource tracker
               if "multiprocessing.spawn" in Path(f"/proc/{child}/cmdline").read_text()]
    assert len(workers) == 2, "the pool's workers did not start"
    time.sleep(1)  # the home job's result is in; A's session, with its own signal handlers, runs
    number = signal.Signals[name]
    os.killpg(process.pid, number) if to_group else process.send_signal(number)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == status, stderr
    assert f"stopped ({name}) after 1 of 2 sessions" in stderr
    deadline = time.monotonic() + 10
    while any(running(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not any(running(pid) for pid in workers), "a worker outlived the evaluation"
    assert not (tmp_path / "summary.json").exists()


def test_ddpg_makes_the_same_gradient_steps_per_simulated_second_on_every_task():
    from tasks.ddpg import DDPGConfig
    config = DDPGConfig()
    assert config.train_every(0.1) == 1  # the arm's 10 Hz: stable-baselines3's one a step
    assert config.train_every(0.02) == 5  # Car Racing's 50 Hz: one every 5 steps, 10 a second too
    assert DDPGConfig(updates_per_second=100.0).train_every(0.02) == 1  # never fewer than one step apart
