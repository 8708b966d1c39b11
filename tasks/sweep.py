"""Sweep session options: a grid of options x variants x sessions, every session one job in one
queue, resumable, on this machine's processes or on Ray.

    python -m tasks.sweep --task reacher --variants A C --sessions 7 --minutes 15 \\
        --grid error-magnitude=0.1,0.3,0.5 --grid replay-interval=5,10 --out DIR [--executor local|ray|ray:ADDRESS]
        [--workers W] [--retries R] [--seed S] [--teacher sim|policy[:PATH]] [-- OPTIONS FOR EVERY SESSION]

Writes DIR/sweep.csv (per point and variant: the median final cost and its central 60%, minutes to
95% of the final improvement, teacher minutes to 3x, 2x, 1.5x the teacher's cost, success rate, and
the command that reruns the point alone), DIR/sweep.md (the table), DIR/plot-OPTION.png (the final
cost against each swept option) and every session's files under DIR/sessions/. Each finished
session's result is written as it ends (DIR/results/): the same command on the same DIR skips what
is done and runs the rest; the same command with a larger --sessions grows the sweep by the new
seeds; a different grid, sessions with other settings (sweep.json keeps each point's session
record and compares them setting by setting), or fewer sessions, is refused. Guide: docs/evaluation.md.
"""

from __future__ import annotations

import argparse
import os
import shlex
import signal
import sys
import time
from collections.abc import Callable
from typing import NoReturn

from dcoach.agent import AgentConfig
from dcoach.errors import ConfigError
from dcoach.evaluation.executor import Failure, Stopped, make_executor
from dcoach.evaluation.sweep import SweepFolder
from dcoach.evaluation.sweep_table import markdown_table, plot_option, sweep_rows, write_csv
from dcoach.session.cli_config import CommandParser, folder_path
from dcoach.registry import TASKS
from dcoach.provenance import code_version
from tasks.batch import Session, SweepRequest, open_batch, plan_sweep
from tasks.jobs import add_preset_option, add_teacher_option, parse_with_session_options


def build_parser() -> argparse.ArgumentParser:
    parser = CommandParser(prog="python -m tasks.sweep", description=__doc__.split("\n\n")[0],
                           short_usage="--task TASK --out DIR [--grid OPTION=V,V ...] [options] [-- SESSION OPTIONS]",
                           epilog="How sweeps resume, and running them on a Ray cluster: docs/evaluation.md.")
    parser.add_argument("--task", required=True, help=f"one of {', '.join(TASKS)}")
    parser.add_argument("--variants", nargs="+", default=["A"], metavar="V",
                        help="variants, e.g. A C, or baselines: ddpg teacher home (default: A)")
    parser.add_argument("--grid", action="append", default=[], metavar="OPTION=V,V",
                        help="a session option and its values (repeat for a grid)")
    parser.add_argument("--sessions", type=int, default=7, help="sessions per point and variant (default: %(default)s)")
    parser.add_argument("--minutes", type=float, default=15.0, help="simulated teacher minutes a session "
                        "(default: %(default)s)")
    parser.add_argument("--out", type=folder_path, required=True, help="the sweep's folder (run again to resume)")
    parser.add_argument("--executor", default="local", metavar="local|ray|ray:ADDRESS",
                        help="this machine, a local Ray, or ray:ADDRESS (default: local)")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1, metavar="N",
                        help="sessions at once, one PyTorch thread each (default: %(default)s)")
    parser.add_argument("--retries", type=int, default=2, help="times a failed session is tried again "
                        "(default: %(default)s)")
    add_preset_option(parser)
    add_teacher_option(parser)
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="session i of every point uses seed S + i "
                        "(default: %(default)s)")
    parser.add_argument("--demonstration-minutes", type=float, default=AgentConfig.demonstration_minutes,
                        metavar="M", help="basic: the demonstration's share of --minutes (default: %(default)s)")
    return parser


def request_of(args: argparse.Namespace) -> SweepRequest:
    """The request of a parsed `python -m tasks.sweep` command line (`parse_with_session_options`)."""
    return SweepRequest(args.task, args.out, tuple(args.variants), tuple(args.grid), args.sessions, args.minutes,
                        args.executor, args.workers, args.retries, args.teacher, args.seed, args.demonstration_minutes,
                        tuple(args.session_options))


def rerun_command(request: SweepRequest, point_options: list[str], variant: str) -> str:
    """The command that reruns one point of the sweep alone, as an evaluation (for people)."""
    options = [*request.session_options, *point_options]
    teacher = [] if request.teacher == "sim" else ["--teacher", shlex.quote(request.teacher)]
    return " ".join(["python -m tasks.evaluate", "--task", request.task, "--variants", variant, "--sessions",
                     str(request.sessions), "--minutes", f"{request.minutes:g}", "--seed", str(request.seed), *teacher,
                     "--out", shlex.quote(str(request.out / "rerun")),
                     *(["--", *map(shlex.quote, options)] if options else [])])


def run_sweep(request: SweepRequest, prog: str = "python -m tasks.sweep") -> None:
    """Run a sweep: plan it (ConfigError before anything runs), run the sessions its folder lacks,
    write its tables and plots. A stop (Ctrl-C, SIGTERM, SIGHUP) raises Stopped once the running
    sessions have stopped."""
    planned = plan_sweep(request, code_version())  # ConfigError before the executor or the folder is made
    executor = make_executor(request.executor, request.workers, retries=request.retries)
    batch = open_batch(planned, SweepFolder(request.out))
    plan, folder, version, out = batch.plan, batch.folder, batch.version, request.out
    points, variants, sessions = plan.points, list(request.variants), request.sessions
    if batch.growth():
        print(batch.growth(), flush=True)
    print(f"{len(points)} point(s) x {len(variants)} variant(s) x {sessions} session(s) = {batch.total} "
          f"sessions; {batch.done_before} done already, {len(batch.todo)} to run ({request.executor}, code {version})",
          flush=True)

    def failed(session: Session, failure: Failure) -> None:
        print(f"\nfailed after {failure.attempts} attempt(s): {failure.job.variant} seed {failure.job.seed} of "
              f"{session[0].label}: {failure.error}", file=sys.stderr, flush=True)

    start = time.perf_counter()
    batch.run(executor, on_failure=failed)
    rows = sweep_rows(folder, points, variants, sessions)
    commands = [rerun_command(request, row.point.options, row.variant) for row in rows]
    write_csv(out / "sweep.csv", rows, commands)
    table = markdown_table(rows)
    (out / "sweep.md").write_text(f"# Sweep of the {request.task}\n\n{table}\n\nCode: {version}. Each row alone: "
                                  "the `command` column of sweep.csv.\n")
    for axis in plan.axes:
        plot_option(out / f"plot-{axis.option}.png", axis, folder, points, variants, sessions, request.task)
    print(table)
    plots = ", ".join(str(out / f"plot-{axis.option}.png") for axis in plan.axes)
    print(f"{len(batch.todo)} sessions in {time.perf_counter() - start:.0f} s; wrote {out / 'sweep.csv'}, "
          f"{out / 'sweep.md'}" + (f", {plots}" if plots else ""))


def run_or_exit(request: SweepRequest, refuse: Callable[[str], NoReturn], prog: str = "python -m tasks.sweep") -> None:
    """run_sweep, a request it refuses given to `refuse` (the message), a stop ending the process
    with 128 + the signal's number."""
    try:
        run_sweep(request, prog)
    except ConfigError as error:
        refuse(str(error))
    except Stopped as stop:
        print(f"\n{prog}: stopped ({stop.signal_name}) after {stop.done} more sessions; run the same command "
              "again to finish the rest", file=sys.stderr)
        raise SystemExit(128 + signal.Signals[stop.signal_name])  # 130, 143 or 129 (SIGHUP)


def main(argv: list[str] | None = None) -> None:
    parser = build_parser()
    run_or_exit(request_of(parse_with_session_options(parser, argv)), parser.error)


if __name__ == "__main__":
    main()
