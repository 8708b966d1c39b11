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
seeds; a different grid or option set, or fewer sessions, is refused. Guide: docs/evaluation.md.
"""

from __future__ import annotations

import argparse
import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

from dcoach.agent import AgentConfig
from dcoach.errors import ConfigError
from dcoach.evaluation.executor import Failure, Stopped, make_executor
from dcoach.evaluation.sweep import (GridAxis, SweepFolder, check_grid_options, grid_points, markdown_table,
                                     plot_option, sweep_rows, write_csv)
from dcoach.session.cli_config import CommandParser, folder_path
from dcoach.session.summary import SessionSummary
from dcoach.tasks import TASKS, task_spec
from tasks.jobs import (BASELINES, SessionJob, add_preset_option, add_teacher_option, check_session_options,
                        parse_with_session_options, run_session_job, stop_if_signalled)


def code_version() -> str:
    """The commit the sweep runs (with '+changes' for a dirty tree), or the package's version."""
    root = Path(__file__).resolve().parents[1]
    try:
        commit = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10).stdout.strip()
        return commit + ("+changes" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        from importlib.metadata import PackageNotFoundError, version
        try:
            return "dcoach-arm-testbed " + version("dcoach-arm-testbed")
        except PackageNotFoundError:
            return "unknown"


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


def session_option_names(task: str, session_options: list[str]) -> list[str]:
    """The options a teaching session of `task` takes, without their dashes ('error-magnitude')."""
    from tasks.settings import teaching_parser
    parser = teaching_parser(task_spec(task), session_options)
    return [option[2:] for action in parser._actions for option in action.option_strings
            if option.startswith("--") and option != "--help"]


def rerun_command(args: argparse.Namespace, point_options: list[str], variant: str) -> str:
    """The command that reruns one point of the sweep alone, as an evaluation."""
    options = [*args.session_options, *point_options]
    teacher = [] if args.teacher == "sim" else ["--teacher", shlex.quote(args.teacher)]
    return " ".join(["python -m tasks.evaluate", "--task", args.task, "--variants", variant, "--sessions",
                     str(args.sessions), "--minutes", f"{args.minutes:g}", "--seed", str(args.seed), *teacher, "--out",
                     shlex.quote(str(args.out / "rerun")), *(["--", *map(shlex.quote, options)] if options else [])])


def main(argv: list[str] | None = None) -> None:
    parser = build_parser()
    args = parse_with_session_options(parser, argv)
    session_options = args.session_options
    try:
        if args.sessions < 1 or args.workers < 1 or args.retries < 0 or not args.minutes > 0:
            raise ConfigError("--sessions, --workers and --minutes must be positive, --retries >= 0")
        axes = [GridAxis.parse(text) for text in args.grid]
        check_grid_options(axes, session_option_names(args.task, session_options), args.task)
        points = grid_points(axes)
        check_session_options(args.task, args.variants, session_options)
        for point in points:
            check_session_options(args.task, args.variants, [*session_options, *point.options],
                                  where=f"options of --grid {point.label}")
        executor = make_executor(args.executor, args.workers, retries=args.retries)
        folder = SweepFolder(args.out)
        version = code_version()
        grown_from = folder.open({"task": args.task, "variants": args.variants, "sessions": args.sessions,
                                  "minutes": args.minutes, "seed": args.seed,
                                  "grid": {axis.option: list(axis.values) for axis in axes},
                                  "session_options": session_options,
                                  "demonstration_minutes": args.demonstration_minutes,
                                  "teacher": args.teacher, "code_version": version})
    except ConfigError as error:
        parser.error(str(error))

    if grown_from is not None:
        print(f"growing the sweep in {args.out} from {grown_from} to {args.sessions} sessions a variant "
              f"(seeds {args.seed + grown_from}-{args.seed + args.sessions - 1} added)", flush=True)
    todo = folder.unfinished(points, args.variants, args.sessions)
    total = len(points) * len(args.variants) * args.sessions
    jobs = [SessionJob(args.task, variant, args.seed + index, args.minutes, folder.session_dir(point, variant, index),
                       args.demonstration_minutes, tuple([*session_options, *point.options]), args.teacher)
            for point, variant, index in todo]
    by_folder = {str(job.out): key for job, key in zip(jobs, todo)}
    print(f"{len(points)} point(s) x {len(args.variants)} variant(s) x {args.sessions} session(s) = {total} "
          f"sessions; {total - len(todo)} done already, {len(todo)} to run ({args.executor}, code {version})",
          flush=True)

    def keep(summary: SessionSummary) -> None:
        stop_if_signalled(summary)
        folder.save_result(*by_folder[summary.session_dir], summary, version)

    def failed(failure: Failure) -> None:
        folder.save_failure(*by_folder[str(failure.job.out)], failure.attempts, failure.error)
        print(f"\nfailed after {failure.attempts} attempt(s): {failure.job.variant} seed {failure.job.seed} of "
              f"{by_folder[str(failure.job.out)][0].label}: {failure.error}", file=sys.stderr, flush=True)

    start = time.perf_counter()
    try:
        if jobs:
            executor.run(run_session_job, jobs, on_result=keep, on_failure=failed)
    except Stopped as stop:
        print(f"\n{parser.prog}: stopped ({stop.signal_name}) after {stop.done} more sessions; run the same command "
              "again to finish the rest", file=sys.stderr)
        raise SystemExit(128 + signal.Signals[stop.signal_name])  # 130, 143 or 129 (SIGHUP)
    rows = sweep_rows(folder, points, args.variants, args.sessions)
    commands = [rerun_command(args, row.point.options, row.variant) for row in rows]
    write_csv(args.out / "sweep.csv", rows, commands)
    table = markdown_table(rows)
    (args.out / "sweep.md").write_text(f"# Sweep of the {args.task}\n\n{table}\n\nCode: {version}. Each row alone: "
                                       "the `command` column of sweep.csv.\n")
    for axis in axes:
        plot_option(args.out / f"plot-{axis.option}.png", axis, folder, points, args.variants, args.sessions, args.task)
    print(table)
    plots = ", ".join(str(args.out / f"plot-{axis.option}.png") for axis in axes)
    print(f"{len(todo)} sessions in {time.perf_counter() - start:.0f} s; wrote {args.out / 'sweep.csv'}, "
          f"{args.out / 'sweep.md'}" + (f", {plots}" if plots else ""))


if __name__ == "__main__":
    main()
