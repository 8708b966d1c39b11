"""Option sweeps: a tiny grid on both executors, the resume after a kill, a refused changed grid,
and jobs that fail (raise, or lose their worker) retried and then reported."""

import csv
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import pytest

from commands import run_here
from dcoach.evaluation.executor import Failure, JobFailed, LocalExecutor, make_executor
from dcoach.evaluation.grid import GridAxis, Point, grid_points
from dcoach.evaluation.sweep import SweepFolder
from dcoach.evaluation.sweep_table import markdown_table, sweep_rows
from dcoach.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
TINY = ["--task", "reacher", "--variants", "A", "--sessions", "2", "--minutes", "0.05", "--grid",
        "error-magnitude=0.2,0.4", "--workers", "2"]


def sweep(*args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    env = dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "tasks.sweep", *args], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=timeout)


def sweep_here(capsys, *args: str) -> subprocess.CompletedProcess:
    """python -m tasks.sweep ARGS run in this process (its workers are processes all the same)."""
    return run_here(capsys, "tasks.sweep", args)


def read_csv(path: Path) -> list[dict]:
    with open(path) as stream:
        return list(csv.DictReader(stream))


# One worker runs this module (pytest -n 2 --dist loadgroup): the sweep below is run once, and the
# tests that start a local Ray instance run one after the other, never two instances side by side.
pytestmark = pytest.mark.xdist_group("ray")


@pytest.fixture(scope="module")
def local_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "local"
    result = sweep(*TINY, "--out", str(out))
    assert result.returncode == 0, result.stderr
    return out, result


def test_a_tiny_sweep_writes_its_csv_table_and_plot(local_sweep):
    out, result = local_sweep
    rows = read_csv(out / "sweep.csv")
    assert [(row["error-magnitude"], row["variant"], row["sessions"]) for row in rows] == [("0.2", "A", "2"),
                                                                                        ("0.4", "A", "2")]
    assert all(0 < float(row["final_cost_median"]) < 1 for row in rows)
    assert float(rows[0]["final_cost_low"]) <= float(rows[0]["final_cost_median"]) <= float(rows[0]["final_cost_high"])
    assert rows[0]["command"].startswith("python -m tasks.evaluate --task reacher --variants A --sessions 2")
    assert rows[0]["command"].endswith("-- --error-magnitude 0.2")
    assert "| error-magnitude=0.4 | A | 2 |" in (out / "sweep.md").read_text()
    assert "| point | variant | sessions | final cost |" in result.stdout
    assert (out / "plot-error-magnitude.png").stat().st_size > 5_000
    # Each session's own summary, with the options of its point.
    summary = json.loads((out / "sessions" / "error-magnitude=0.4" / "A-1" / "summary.json").read_text())
    assert summary["agent_config"]["error_magnitude"] == 0.4 and summary["seed"] == 1


def test_a_local_ray_instance_gives_the_same_results_session_for_session(local_sweep, tmp_path):
    pytest.importorskip("ray")
    out, _ = local_sweep
    result = sweep(*TINY, "--out", str(tmp_path / "ray"), "--executor", "ray")
    assert result.returncode == 0, result.stderr
    for point in ("error-magnitude=0.2", "error-magnitude=0.4"):
        for index in (0, 1):
            local = json.loads((out / "results" / point / f"A-{index}.json").read_text())["summary"]
            ray = json.loads((tmp_path / "ray" / "results" / point / f"A-{index}.json").read_text())["summary"]
            assert ray["final_cost"] == local["final_cost"] and ray["corrections"] == local["corrections"]


def test_running_it_again_skips_what_is_done_and_a_changed_grid_is_refused(local_sweep, capsys):
    out, _ = local_sweep
    again = sweep_here(capsys, *TINY, "--out", str(out))
    assert again.returncode == 0 and "4 done already, 0 to run" in again.stdout
    changed = sweep_here(capsys, *[arg.replace("0.2,0.4", "0.2,0.5") for arg in TINY], "--out", str(out))
    assert changed.returncode == 2
    assert "holds another sweep; grid: the folder has {'error-magnitude': ['0.2', '0.4']}" in changed.stderr
    other = sweep_here(capsys, *TINY, "--out", str(out), "--", "--dead-zone", "0.05")
    # the sessions' records differ, and the message names the setting
    assert other.returncode == 2 and "A teacher.dead_zone: the folder has 0.0, this command 0.05" in other.stderr


def test_a_larger_session_count_grows_the_sweep_and_keeps_what_is_done(tmp_path, capsys):
    out = tmp_path / "grown"
    args = ["--task", "reacher", "--variants", "A", "--minutes", "0.05", "--workers", "1", "--out", str(out)]
    assert sweep_here(capsys, *args, "--sessions", "1").returncode == 0
    first = out / "results" / "defaults" / "A-0.json"
    kept = first.stat().st_mtime_ns
    grown = sweep_here(capsys, *args, "--sessions", "2")
    assert grown.returncode == 0, grown.stderr
    assert "from 1 to 2 sessions a variant (seeds 1-1 added)" in grown.stdout and "1 done already, 1 to run" in grown.stdout
    assert first.stat().st_mtime_ns == kept  # not run again
    assert json.loads((out / "results" / "defaults" / "A-1.json").read_text())["summary"]["seed"] == 1
    assert json.loads((out / "sweep.json").read_text())["sessions"] == 2
    assert [row["sessions"] for row in read_csv(out / "sweep.csv")] == ["2"]
    shrunk = sweep_here(capsys, *args, "--sessions", "1")
    assert shrunk.returncode == 2 and "sessions: the folder has 2, this command 1" in shrunk.stderr
    assert "grows by more sessions but does not shrink" in shrunk.stderr
    other = sweep_here(capsys, *args, "--sessions", "3", "--seed", "5")  # growing does not excuse another difference
    assert other.returncode == 2 and "seed: the folder has 0, this command 5" in other.stderr
    assert json.loads((out / "sweep.json").read_text())["sessions"] == 2


def test_a_killed_sweep_rerun_loses_only_the_sessions_that_were_running(tmp_path, capsys):
    out = tmp_path / "killed"
    # Sessions of a few seconds each, one at a time: the kill falls while the third runs.
    args = ["--task", "reacher", "--variants", "A", "--sessions", "2", "--minutes", "0.1", "--grid",
            "error-magnitude=0.2,0.4", "--workers", "1", "--out", str(out)]
    env = dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT))
    process = subprocess.Popen([sys.executable, "-m", "tasks.sweep", *args], cwd=ROOT, env=env,
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while len(list((out / "results").glob("*/*.json"))) < 2 and time.monotonic() < deadline:
        time.sleep(0.1)
    process.kill()  # SIGKILL: no handler runs
    process.wait()
    kept = {path: path.stat().st_mtime_ns for path in (out / "results").glob("*/*.json")}
    assert 2 <= len(kept) < 4
    result = sweep_here(capsys, *args)  # the rerun, in this process
    assert result.returncode == 0, result.stderr
    assert f"{len(kept)} done already, {4 - len(kept)} to run" in result.stdout
    assert all(path.stat().st_mtime_ns == mtime for path, mtime in kept.items())  # not run again
    assert len(list((out / "results").glob("*/*.json"))) == 4


def test_grid_points_options_and_bad_grids(tmp_path, monkeypatch, capsys):
    points = grid_points([GridAxis.parse("error-magnitude=0.1,0.3"), GridAxis.parse("centred-input=true,false")])
    assert [point.label for point in points] == [
        "error-magnitude=0.1 centred-input=true", "error-magnitude=0.1 centred-input=false",
        "error-magnitude=0.3 centred-input=true", "error-magnitude=0.3 centred-input=false"]
    assert points[1].options == ["--error-magnitude", "0.1", "--no-centred-input"]
    assert grid_points([]) == [Point(())]
    for bad in ("error-magnitude", "=0.1", "error-magnitude=", "a=1,1"):
        with pytest.raises(ConfigError, match="--grid"):
            GridAxis.parse(bad)
    monkeypatch.chdir(tmp_path)
    result = sweep_here(capsys, "--task", "reacher", "--out", "x", "--grid", "bogus-option=1,2")
    assert result.returncode == 2 and "--grid bogus-option: no session option has that name" in result.stderr
    assert "after '--'" not in result.stderr  # the grid's typo, not the options after '--'



def test_a_grid_option_must_be_named_in_full(tmp_path, capsys):
    from tasks.sweep import main
    for abbreviation in ("error-magnitud", "err"):  # argparse would take either for --error-magnitude
        with pytest.raises(SystemExit) as stop:
            main(["--task", "reacher", "--out", str(tmp_path / "s"), "--grid", f"{abbreviation}=0.1"])
        error = capsys.readouterr().err
        assert stop.value.code == 2 and f"--grid {abbreviation}: no session option has that name" in error
        assert "did you mean error-magnitude" in error
    with pytest.raises(SystemExit):  # a bad value names the grid point, not the options after '--'
        main(["--task", "reacher", "--out", str(tmp_path / "s"), "--grid", "error-magnitude=abc"])
    error = capsys.readouterr().err
    assert "--grid error-magnitude=abc" in error and "after '--'" not in error
    assert not (tmp_path / "s").exists()


def square(x: int) -> int:
    return x * x


def fails_on_odd(x: int) -> int:
    if x % 2:
        raise ValueError(f"odd input {x}")
    return x


def dies_the_first_time(marker: str) -> str:
    """Kills its own worker process the first time it runs (a lost worker), succeeds after."""
    path = Path(marker)
    if not path.exists():
        path.write_text("died once")
        os._exit(9)
    return "survived"


@pytest.mark.parametrize("executor", ["local", "ray"])
def test_jobs_that_raise_are_retried_then_reported_and_a_lost_worker_is_retried(executor, tmp_path, monkeypatch):
    if executor == "ray":
        pytest.importorskip("ray")
        monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(Path(__file__).parent), str(ROOT)]))
    run = make_executor(executor, workers=2, retries=1, progress=False)
    failures: list[Failure] = []
    results = run.run(fails_on_odd, [0, 1, 2, 3], on_failure=failures.append)
    assert sorted(results) == [0, 2]
    assert sorted(f.job for f in failures) == [1, 3] and all(f.attempts == 2 for f in failures)
    assert "odd input" in failures[0].error
    assert run.run(dies_the_first_time, [str(tmp_path / "marker")]) == ["survived"]


def test_without_a_failure_handler_a_failed_job_stops_the_run():
    with pytest.raises(JobFailed, match="odd input 1"):
        LocalExecutor(2, retries=0, progress=False).run(fails_on_odd, [0, 1, 2, 4, 6])
    assert sorted(LocalExecutor(2, progress=False).run(square, [1, 2, 3])) == [1, 4, 9]


def test_a_failed_session_is_reported_in_the_table(tmp_path):
    folder = SweepFolder(tmp_path)
    point = Point((("error-magnitude", "0.2"),))
    folder.save_failure(point, "A", 0, 3, "RuntimeError: its worker process died")
    rows = sweep_rows(folder, [point], ["A"], 1)
    assert rows[0].sessions == 0 and rows[0].failed == 1 and rows[0].figures is None
    assert "| error-magnitude=0.2 | A | 0 (1 failed) | - |" in markdown_table(rows)


def test_an_unknown_executor_is_refused():
    with pytest.raises(ConfigError, match="unknown executor 'slurm'; allowed: local, ray"):
        make_executor("slurm", workers=1)


def test_the_ablation_report_reads_a_sweep_folder(local_sweep, capsys):
    from tasks.ablation import main as ablation
    out, _ = local_sweep
    ablation([str(out)])
    report = capsys.readouterr().out
    assert report.startswith("### reacher (seeds 0-1, 0.05 min)")
    assert "error-magnitude=0.2:" in report and "error-magnitude=0.4:" in report
    assert report.count("| A | 2 | ") == 2
    assert "- (1)" not in report and "- (2)" not in report  # A alone tests no claim
    with pytest.raises(SystemExit):
        ablation([str(out / "sessions")])


def test_the_ablation_plot_has_a_panel_a_point_with_each_variants_sessions(local_sweep, tmp_path, capsys):
    from tasks.ablation import folder_report, main as ablation
    out, _ = local_sweep
    _, panels = folder_report(out)
    assert [panel.title.split("\n")[0] for panel in panels] == [  # in words, not the part's folder name
        "reacher, seeds 0-1, tuned preset, --error-magnitude 0.2", "reacher, seeds 0-1, tuned preset, --error-magnitude 0.4"]
    summaries = [json.loads(path.read_text()) for path in sorted((out / "sessions" / "error-magnitude=0.2").glob("A-*/summary.json"))]
    first = panels[0]
    assert first.metric == "cost" and len(first.curves["A"]) == 2 and all(len(seconds) for seconds, _ in first.curves["A"])
    assert first.teacher == pytest.approx(statistics.median(s["teacher_cost"] for s in summaries))
    assert first.home == pytest.approx(statistics.median(s["home_cost"] for s in summaries))
    ablation([str(out), "--plot", str(tmp_path / "curves.png")])
    assert f"wrote {tmp_path / 'curves.png'} (2 panels)" in capsys.readouterr().out
    assert (tmp_path / "curves.png").stat().st_size > 5_000


def test_a_studys_sessions_csv_has_a_row_for_each_finished_session(local_sweep, tmp_path):
    from benchmarks.studies import write_sessions_csv
    out, _ = local_sweep
    assert write_sessions_csv(tmp_path / "sessions.csv", [out]) == 4
    rows = read_csv(tmp_path / "sessions.csv")
    assert [(row["part"], row["point"], row["variant"], row["seed"]) for row in rows] == [
        ("local", f"error-magnitude={e}", "A", seed) for e in ("0.2", "0.4") for seed in ("0", "1")]
    kept = json.loads((out / "sessions" / "error-magnitude=0.4" / "A-1" / "summary.json").read_text())
    assert float(rows[3]["final_cost"]) == pytest.approx(kept["final_cost"]) and rows[3]["final_return"] == ""
    assert int(rows[3]["corrections"]) == kept["corrections"] and rows[3]["code"]


def test_a_folder_made_before_a_setting_existed_resumes_as_the_code_ran_before_it(tmp_path):
    """A sweep folder whose records lack a setting added since (here agent.random_shift) ran its
    sessions as the code did before it existed (its legacy value, no shift), whatever the default
    is now: a request at that value resumes it, the default's shift on the reacher is refused."""
    from tasks.batch import SweepRequest, open_batch, plan_sweep

    def plan(*options: str):
        return plan_sweep(SweepRequest("reacher", tmp_path, ("A",), ("error-magnitude=0.2",), 1, 0.05, "local", 1, 0,
                                       "sim", 0, 2.0, options), "test")
    open_batch(plan(), SweepFolder(tmp_path))
    manifest = json.loads((tmp_path / "sweep.json").read_text())
    for record in manifest["records"].values():
        del record["settings"]["agent"]["random_shift"]
    (tmp_path / "sweep.json").write_text(json.dumps(manifest))
    assert open_batch(plan("--random-shift", "0"), SweepFolder(tmp_path)).todo  # resumes: nothing ran yet
    with pytest.raises(ConfigError, match="agent.random_shift: the folder has 0, this command 4"):
        open_batch(plan(), SweepFolder(tmp_path))
