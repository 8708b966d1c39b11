"""Measure learning the way the paper did: several teaching sessions per variant, cost against
teacher time, against the teacher's and the home pose's levels.

    python -m tasks.evaluate --task reacher|pusher|car_racing --variants A B C basic coach --sessions 7 --minutes 15
                             --out DIR [--workers W] [--seed S] [--demonstration-minutes M] [--teacher sim|policy[:PATH]]
                             [-- SESSION OPTIONS]
    python -m tasks.evaluate --task reacher --policy PATH [--episodes N] [--seed S] [-- --scene cluttered]

Writes DIR/curves.csv (variant, session, simulated second, cost averaged over that second; for
car_racing, whose figure is the episode return, the return of the last episode ended by then),
DIR/summary.json (per variant: median final cost with the interval holding the central 60% of
sessions, simulated minutes to reach 95% of the final improvement over the home cost, the
teacher minutes to reach 3x, 2x and 1.5x the teacher's cost (the paper's human effort), corrections,
success rate for the pusher; the teacher's and home references) and DIR/curves.png (the cost
curves, and a bar chart of the teacher minutes to those levels).

`--teacher policy[:PATH]` teaches every session with an image policy's checkpoint instead of the
task's state-based expert (the paper's Car Racing set-up; `policy` alone is the task's shipped
one); the teacher baseline is then that policy acting.

Options after `--` go to every teaching session (not to the ddpg, teacher and home baselines;
ddpg takes the held-out ones, --held-out-episodes and --held-out-every, for its actor alone), as
`python -m tasks.TASK` takes them: `-- --error-magnitude 0.4 --dead-zone 0.02` evaluates those
settings; summary.json keeps them. The options this script sets itself are refused there. With
`--policy`, the environment's options there (`-- --scene cluttered`) set where it is evaluated.

Each finished session's result is kept as it ends (DIR/evaluation.json says what the evaluation
is, DIR/results/ holds the results): after Ctrl-C, a kill or a crash, the same command on the same
DIR runs only the sessions that are not done; with a larger --sessions it adds the new seeds.
Other settings, variants, seeds or fewer sessions are refused, naming what differs; --force
starts afresh, replacing the evaluation in DIR whole.

Teacher time is the session's whole simulated time: basic D-COACH's demonstration counts in it
(its curve starts after the demonstration); COACH runs on the state observation (--obs state).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import os
import shutil
import signal
import sys
import time
from pathlib import Path

from dcoach.agent import AgentConfig
from dcoach.errors import CheckpointError, ConfigError, FolderError
from dcoach.folders import check_writable, refuse_kind
from dcoach.evaluation.executor import JobFailed, Stopped, make_executor
from dcoach.evaluation.figure import plot_curves, summary_table
from dcoach.evaluation.metrics import session_curve, summarise_variants
from dcoach.evaluation.sweep import EVALUATION_MANIFEST, FAILURES_FOLDER, RESULTS_FOLDER, EvaluationFolder
from dcoach.session.cli_config import CommandParser, CompactRawDescriptionHelpFormatter
from dcoach.registry import TASKS, task_spec
from dcoach.variants import is_variant, variant_spec
from dcoach.session.settings import resolve_settings
from dcoach.provenance import code_version
from tasks.batch import Batch, SweepRequest, open_batch, plan_sweep
from tasks.jobs import (BASELINES, add_preset_option, add_teacher_option, check_session_options,
                        parse_with_session_options, session_layer)

SESSION_FOLDER = "sessions"
"""Each session's own files go to OUT/sessions/VARIANT-INDEX."""


EVALUATION_FILES = ("summary.json", "curves.csv", "curves.png", SESSION_FOLDER, EVALUATION_MANIFEST, RESULTS_FOLDER,
                    FAILURES_FOLDER)
"""What an evaluation writes to its --out folder."""


def earlier_evaluation(out: Path) -> list[str]:
    """The files and folders of an earlier evaluation in `out` (none: the folder is new or unrelated)."""
    return [name for name in EVALUATION_FILES if (out / name).exists()]


def evaluation_request(args: argparse.Namespace) -> SweepRequest:
    """The batch of a parsed command line: a sweep of one point (no grid) on this machine's
    processes, a failed session tried no second time."""
    return SweepRequest(args.task, args.out, tuple(args.variants), (), args.sessions, args.minutes, "local",
                        args.workers, 0, args.teacher, args.seed, args.demonstration_minutes,
                        tuple(args.session_options))


def evaluate_sessions(batch: Batch) -> dict:
    """Run the sessions the evaluation's folder lacks on the request's processes, then write
    curves.csv, summary.json and curves.png from every finished session. Ctrl-C or SIGTERM stops
    all sessions and raises Stopped (the finished ones are kept: the same command finishes the
    rest); a session that fails stops the others too (JobFailed)."""
    request = batch.plan.request
    out, variants = request.out, list(request.variants)
    start = time.perf_counter()
    batch.run(make_executor(request.executor, request.workers, retries=request.retries))
    [point] = batch.plan.points
    summaries = batch.summaries(point)
    metric = task_spec(request.task).metric
    curves = {(s.variant, s.seed): session_curve(Path(s.session_dir), metric) for s in summaries}
    with open(out / "curves.csv", "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(["variant", "session", "time_s", metric])
        for s in summaries:
            for second, value in zip(*curves[(s.variant, s.seed)]):
                writer.writerow([s.variant, s.seed - request.seed, int(second), f"{value:.6f}"])
    summary = summarise_variants(summaries, curves, variants, metric)
    if metric != "cost":  # a cost task's summary.json is as it always was
        summary["metric"] = metric
    if request.teacher != "sim":
        summary["teacher"] = request.teacher
    summary.update(task=request.task, sessions=request.sessions, minutes=request.minutes, seed=request.seed,
                   session_options=list(request.session_options), wall_s=time.perf_counter() - start)
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    plot_curves(out / "curves.png", request.task, curves, summary, BASELINES)
    return summary


def open_evaluation(args: argparse.Namespace) -> Batch:
    """The evaluation's batch in its --out folder: a new folder starts; a folder of the same
    request resumes (or grows, for more --sessions); another evaluation is refused naming what
    differs, and an evaluation made before evaluations resumed (it has no evaluation.json), unless
    --force replaces either whole. ConfigError or FolderError before anything runs."""
    out: Path = args.out
    refuse_kind(out, "a folder for an evaluation", "--out", *EvaluationFolder.markers)
    check_writable(out, "--out")
    plan = plan_sweep(evaluation_request(args), code_version())
    earlier = earlier_evaluation(out)
    if earlier and not args.force and not (out / EVALUATION_MANIFEST).exists():
        raise ConfigError(f"--out {out} already holds an earlier evaluation ({', '.join(earlier)}) that cannot be "
                          "resumed: give --out a new folder, or add --force to replace it")
    for name in earlier if args.force else ():  # replaced whole: no session of the earlier one is left beside the new
        path = out / name
        shutil.rmtree(path) if path.is_dir() else path.unlink()
    return open_batch(plan, EvaluationFolder(out))


def evaluate_policy(args: argparse.Namespace) -> dict:
    """A saved policy acting alone (no learning) over held-out episodes."""
    from dcoach import load_policy
    from dcoach.session import held_out_performance, held_out_returns
    spec = task_spec(args.task)
    network, metadata = load_policy(args.policy, task=args.task)
    env_config = spec.env_config()
    if args.session_options:  # the environment's options after '--', e.g. --scene cluttered
        env_config = resolve_settings(spec, session_layer(args.task, args.session_options)).env
    # A policy of a state (D,) acts on the state observation.
    env = spec.make_env(config=dataclasses.replace(env_config, obs="state" if len(network.obs_shape) == 1 else "image"))
    if tuple(env.observation_space.shape) != tuple(network.obs_shape):
        raise CheckpointError(f"{args.policy} expects images of shape {network.obs_shape}, the {args.task} "
                              f"gives {env.observation_space.shape}")
    result = {"task": args.task, "policy": str(args.policy), "episodes": args.episodes,
              "session_options": list(args.session_options)}
    success_rate = None
    if spec.metric == "return":
        result["mean_return"] = held_out_returns(env, network.act, args.episodes, args.seed)
    else:
        result["mean_cost"], success_rate = held_out_performance(env, network.act, args.episodes, args.seed)
    env.close()
    result.update({k: v for k, v in metadata.items() if k != "task"})
    if success_rate is not None:
        result["success_rate"] = success_rate
    return result


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(prog="python -m tasks.evaluate", description=__doc__,
                           short_usage="--task TASK (--out DIR [--variants V ...] | --policy PATH) [options] "
                                       "[-- SESSION OPTIONS]",
                           formatter_class=CompactRawDescriptionHelpFormatter,
                           epilog="The figures and how they are measured: docs/evaluation.md.")
    parser.add_argument("--task", required=True, help=f"one of {', '.join(TASKS)}")
    parser.add_argument("--variants", nargs="+", default=["A", "B", "C"], metavar="V",
                        help="e.g. A B C, or the baselines ddpg teacher home (default: A B C)")
    parser.add_argument("--sessions", type=int, default=7, help="teaching sessions per variant (default: %(default)s)")
    parser.add_argument("--minutes", type=float, default=15.0,
                        help="simulated teacher minutes per session (default: %(default)s)")
    parser.add_argument("--out", type=Path, metavar="DIR", help="folder for summary.json, curves and the sessions")
    parser.add_argument("--force", action="store_true",
                        help="start afresh, replacing the evaluation in DIR (default: resume it)")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1, metavar="N",
                        help="sessions at once, one PyTorch thread each (default: %(default)s)")
    add_preset_option(parser)
    add_teacher_option(parser)
    parser.add_argument("--seed", type=int, default=0,
                        help="session i of every variant uses seed S + i (default: %(default)s)")
    parser.add_argument("--demonstration-minutes", type=float, default=AgentConfig.demonstration_minutes,
                        metavar="M", help="basic: the demonstration's share of --minutes (default: %(default)s)")
    parser.add_argument("--policy", type=Path, metavar="PATH", help="evaluate this checkpoint without learning")
    parser.add_argument("--episodes", type=int, default=10, help="held-out episodes for --policy (default: %(default)s)")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON instead of a table")
    args = parse_with_session_options(parser, argv)
    session_options = args.session_options
    try:
        if args.sessions < 1 or args.workers < 1 or args.episodes < 1 or not args.minutes > 0:
            raise ConfigError("--sessions, --workers, --episodes and --minutes must be positive")
        demonstrating = [v for v in args.variants if is_variant(v) and variant_spec(v).demonstrates]
        if demonstrating and not 0 < args.demonstration_minutes < args.minutes:
            raise ConfigError(f"--demonstration-minutes {args.demonstration_minutes:g} must lie between 0 and "
                              f"--minutes {args.minutes:g}: {demonstrating[0]}'s demonstration is part of its teacher "
                              "time")
        check_session_options(args.task, args.variants, session_options)
        if args.policy is not None:
            if args.out is not None:  # else it would be ignored without a word
                raise ConfigError("--policy prints its figures and writes no files (--json prints them as JSON); "
                                  "--out DIR is for an evaluation of teaching sessions: give one or the other")
            result = evaluate_policy(args)
            if args.json:
                print(json.dumps(result, indent=2))
                return
            success = "" if "success_rate" not in result else f", success rate {result['success_rate']:.2f}"
            figure = (f"mean return {result['mean_return']:.1f}" if "mean_return" in result else
                      f"mean cost {result['mean_cost']:.4f}")
            print(f"{args.policy}: {figure} over {result['episodes']} held-out episodes"
                  f"{success} ({result['kind']}, variant {result.get('variant', '?')})")
            return
        if args.out is None:
            raise ConfigError("--out DIR is needed to evaluate teaching sessions")
        batch = open_evaluation(args)
    except (ConfigError, CheckpointError, FolderError) as error:
        print(f"{parser.prog}: error: {error}", file=sys.stderr)
        raise SystemExit(2)
    if batch.growth():
        print(batch.growth(), flush=True)
    elif batch.done_before:
        print(f"resuming the evaluation in {args.out}: {batch.done_before} of {batch.total} sessions done already, "
              f"{len(batch.todo)} to run", flush=True)
    try:
        summary = evaluate_sessions(batch)
    except JobFailed as failed:
        job = failed.failure.job
        print(f"\n{parser.prog}: the {job.variant} session of seed {job.seed} failed, which stops the evaluation: "
              f"{failed.failure.error} (the same command runs it and the other unfinished sessions again)",
              file=sys.stderr)
        raise SystemExit(1)
    except Stopped as stop:
        print(f"\n{parser.prog}: stopped ({stop.signal_name}) after {batch.done_before + stop.done} of "
              f"{batch.total} sessions: no summary written yet; the finished sessions' files are in "
              f"{args.out / SESSION_FOLDER}: run the same command again to finish the rest", file=sys.stderr)
        raise SystemExit(128 + signal.Signals[stop.signal_name])  # 130, 143 or 129 (SIGHUP)
    print(json.dumps(summary, indent=2) if args.json else summary_table(summary))
    print(f"wrote {args.out / 'summary.json'} (every figure), {args.out / 'curves.csv'}, {args.out / 'curves.png'}; "
          f"each session's files in {args.out / SESSION_FOLDER}")


if __name__ == "__main__":
    main()
