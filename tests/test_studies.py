"""The long studies' plans: what each part runs, what --plan prints and that it runs nothing, and
that a part's command is a sweep a user could run alone."""

import shlex
from pathlib import Path

import pytest

from benchmarks import (ablation_study, car_paper_study, car_study, claims_study, duckie_study, methods_study,
                        teacher_study)
from benchmarks.studies import Part, run_study
from tasks.batch import plan_sweep
from tasks.jobs import parse_with_session_options
from tasks.sweep import build_parser as sweep_parser
from tasks.sweep import request_of


def test_plan_prints_each_parts_sessions_and_cost_and_runs_nothing(tmp_path, capsys):
    parts = [Part("one", "reacher", ("A", "B"), 0, sessions=30, grid=("preset=tuned,paper",), minutes=10),
             Part("car", "car_racing", ("A",), 0, sessions=6, grid=(), minutes=20, pace=0.4)]
    run_study(parts, "a study", "prog", ["--out", str(tmp_path / "study"), "--plan", "--workers", "2"])
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[:3] == ["one", "120", "sessions"] and "~1.0 h left on 2 workers" in lines[0]  # x 10 min x 0.1 / 2
    assert lines[1].split()[:3] == ["car", "6", "sessions"] and "~0.4 h" in lines[1]  # x 20 min x 0.4 / 2
    assert lines[2].split()[:4] == ["in", "all", "126", "sessions"] and "~1.4 h" in lines[2]
    assert not (tmp_path / "study").exists()
    from dcoach.evaluation.grid import Point
    from dcoach.evaluation.sweep import SweepFolder
    from dcoach.session.summary import SessionSummary
    folder = SweepFolder(tmp_path / "study" / "car")
    for index in range(3):  # what the plan counts: a finished session's readable result file
        summary = SessionSummary(task="car_racing", variant="A", seed=index, minutes=20, steps=60000, corrections=100,
                                 final_cost=None, teacher_cost=None, home_cost=None, wall_s=1, realtime_factor=1)
        folder.save_result(Point(()), "A", index, summary, "test")
    folder.result_path(Point(()), "A", 3).write_text("{}")  # a damaged result is no finished session
    run_study(parts, "a study", "prog", ["--out", str(tmp_path / "study"), "--plan", "--workers", "2"])
    lines = capsys.readouterr().out.splitlines()
    assert lines[1].split()[:5] == ["car", "6", "sessions", "3", "done"] and "~0.2 h left" in lines[1]  # half of 0.4
    assert lines[2].split()[:6] == ["in", "all", "126", "sessions", "3", "done"] and "~1.2 h left" in lines[2]
    assert not (tmp_path / "study" / "one" / "sweep.json").exists()
    with pytest.raises(SystemExit):
        run_study(parts, "a study", "prog", ["--out", str(tmp_path), "--only", "nope"])
    assert "unknown part(s) nope; the parts: one, car" in capsys.readouterr().err


@pytest.mark.parametrize("study", [ablation_study, teacher_study, car_study, claims_study, duckie_study, methods_study,
                                   car_paper_study])
def test_every_part_is_a_sweep_the_sweep_command_accepts(study, tmp_path):
    names = [part.name for part in study.plan()]
    assert len(names) == len(set(names))
    for part in study.plan():
        request = part.sweep_request(tmp_path, workers=2)
        plan_sweep(request, "test")  # every point's record is made, as the sweep makes them
        # the command printed for people is the same sweep
        command = shlex.split(part.command_line(tmp_path, workers=2))
        assert command[1:3] == ["-m", "tasks.sweep"]
        assert request_of(parse_with_session_options(sweep_parser(), command[3:])) == request


def test_a_reacher_part_of_tuned_sessions_reruns_as_published_whatever_the_default_is_now(tmp_path):
    """The reacher's tuned default took the shift and an update every step after the studies ran:
    their tuned parts pin what they ran with; a part naming a pinned setting keeps its own."""
    def agent(part: Part, point: int = 0):
        return plan_sweep(part.sweep_request(tmp_path, workers=1), "test").settings(part.points[point], "A", 0).agent
    published = agent(Part("p", "reacher", ("A",), 0, grid=("preset=tuned",)))
    assert (published.random_shift, published.replay_interval) == (0, 5)
    shifted = agent(Part("p", "reacher", ("A",), 0, grid=("preset=tuned", "random-shift=4")))
    assert (shifted.random_shift, shifted.replay_interval) == (4, 5)
    both = Part("p", "reacher", ("A",), 0, grid=("preset=tuned,paper",))
    assert both.pins() == {} and agent(both, 1).replay_interval == 10  # the paper's sessions stay the paper's
    assert Part("p", "pusher", ("A",), 0, grid=("preset=tuned",)).pins() == {}  # its default has not changed


def test_the_ablation_runs_the_cluttered_reacher_at_the_registrys_epsilons():
    """The second seed set's cluttered parts take epsilon from the registry's scene choices (the
    first set's tuned part keeps the 0.012 it ran at)."""
    from dcoach.registry import task_spec
    registry = {preset: table["AgentConfig.ae_threshold"].value
                for preset, table in task_spec("reacher").scene_choices["cluttered"].items()}
    parts = {part.name: part for part in ablation_study.plan()}
    for preset, epsilon in registry.items():
        options = parts[f"reacher-cluttered-{preset}-s100"].options
        assert float(options[options.index("--ae-threshold") + 1]) == epsilon
    first = parts["reacher-cluttered-tuned-s0"].options
    assert first[first.index("--ae-threshold") + 1] == ablation_study.CLUTTERED_S0_EPSILON_TUNED


def test_the_car_study_scores_every_taught_session_held_out():
    for part in car_study.plan():
        assert part.task == "car_racing" and part.minutes == 20
        assert part.sessions == 7 or part.name.startswith("car-epsilon")
        if part.variants != ("ddpg",):
            assert part.options == ("--held-out-episodes", "10")
    assert {part.grid for part in car_study.plan() if part.variants == ("A", "B", "C")} == {
        ("preset=tuned",), ("preset=paper",)}
    assert "--teacher" not in car_study.plan()[0].command_line(Path("study"), workers=2)


def test_the_papers_set_up_is_30_image_taught_sessions_a_variant_scored_over_time():
    parts = {part.name: part for part in car_paper_study.plan()}
    paper = [part for name, part in parts.items() if name.startswith("car-paper-policy")]
    assert sum(part.sessions for part in paper) == 30 and {part.grid for part in paper} == {("preset=paper",)}
    assert len({part.seed for part in paper}) == 3 and all(part.variants == ("A", "B", "C") for part in paper)
    for part in parts.values():
        assert part.task == "car_racing" and part.minutes == 20 and part.options == claims_study.HELD_OUT_CURVE
    request = paper[0].sweep_request(Path("study"), workers=2)
    assert request.teacher.startswith("policy:/")
    command = shlex.split(paper[0].command_line(Path("study"), workers=2))
    assert command[command.index("--teacher") + 1] == "policy"
    # each rate point moves one setting of the base's, on the seeds of the base's first 7 sessions
    for name in ("car-rate-alpha", "car-rate-tau", "car-rate-clock"):
        assert parts[name].seed == paper[0].seed and parts[name].grid[0] == "preset=paper"
        assert parts[name].teacher == paper[0].teacher and parts[name].sessions == 7 <= paper[0].sessions
    assert parts["car-tuned-expert-s0"].teacher == "sim" == parts["car-paper-expert-s0"].teacher


@pytest.mark.parametrize("name, status", [("SIGTERM", 143), ("SIGHUP", 129), ("SIGKILL", -9)])
def test_stopping_a_study_stops_its_running_sweep_and_its_sessions(tmp_path, name, status):
    """A SIGTERM to the study (a scheduler's stop, `kill`) or a SIGHUP (its terminal closed) reaches
    the part's sweep: it stops its sessions and says how to continue, the study says so too and
    exits 128 + the signal's number; a study killed outright takes its sweep with it. No process of
    it (the sweep, its session workers) is left running."""
    import os
    import signal
    import subprocess
    import sys
    import time
    out, log = tmp_path / "study", tmp_path / "study.log"
    script = ("from benchmarks.studies import Part, run_study\n"
              "run_study([Part('long', 'reacher', ('A',), 0, sessions=2, grid=(), minutes=30)], 'a study', 'prog',"
              f" ['--out', {str(out)!r}, '--workers', '1'])\n")
    mark = {"STUDY_TEST_MARK": str(tmp_path)}  # inherited by every process the study starts
    started = out / "long" / "sessions" / "defaults" / "A-0"  # a session worker has begun
    with open(log, "w") as stream:
        study = subprocess.Popen([sys.executable, "-c", script], stdout=stream, stderr=subprocess.STDOUT,
                                 env={**os.environ, "OMP_NUM_THREADS": "1", **mark})
    try:
        deadline = time.monotonic() + 300  # only a bound for a broken run: the wait ends when the session starts
        while not started.exists() and study.poll() is None and time.monotonic() < deadline:
            time.sleep(0.2)
        study.send_signal(signal.Signals[name])
        assert study.wait(timeout=300) == status, log.read_text()
        if name == "SIGKILL":  # no handler ran: the kernel ends the sweep, and the sweep's death its workers
            deadline = time.monotonic() + 60
            while processes_with(mark) and time.monotonic() < deadline:
                time.sleep(0.2)
        else:
            text = log.read_text()
            assert f"stopped ({name}) after 0 more sessions; run the same command again" in text
            assert text.rstrip().endswith(f"stopped ({name}); run the same command again to continue the study")
        assert processes_with(mark) == []
    finally:
        for pid in processes_with(mark):
            os.kill(pid, signal.SIGKILL)


def processes_with(environment: dict[str, str]) -> list[int]:
    """The running processes whose environment has these entries."""
    import os
    wanted = [f"{key}={value}".encode() for key, value in environment.items()]
    found = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            with open(f"/proc/{pid}/environ", "rb") as stream:
                entries = stream.read().split(b"\0")
        except OSError:  # it ended meanwhile, or is not ours
            continue
        if all(entry in entries for entry in wanted):
            found.append(int(pid))
    return found
