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
from dcoach.evaluation.executor import JobFailed, LocalExecutor, Stopped
from dcoach.evaluation.figure import plot_curves, summary_table
from dcoach.evaluation.metrics import session_curve, summarise_variants
from dcoach.session.cli_config import CommandParser, CompactRawDescriptionHelpFormatter
from dcoach.registry import TASKS, task_spec
from dcoach.variants import is_variant, variant_spec
from dcoach.session.settings import resolve_settings
from tasks.jobs import (BASELINES, SessionJob, baseline_held_out, add_preset_option, add_teacher_option, check_session_options,
                        job_settings, parse_with_session_options, run_session_job, session_layer, stop_if_signalled)

SESSION_FOLDER = "sessions"
"""Each session's own files go to OUT/sessions/VARIANT-INDEX."""


EVALUATION_FILES = ("summary.json", "curves.csv", "curves.png", SESSION_FOLDER)
"""What an evaluation writes to its --out folder."""


def earlier_evaluation(out: Path) -> list[str]:
    """The files and folders of an earlier evaluation in `out` (none: the folder is new or unrelated)."""
    return [name for name in EVALUATION_FILES if (out / name).exists()]


def evaluate_sessions(args: argparse.Namespace) -> dict:
    """Run every session of every variant on `args.workers` processes; write curves.csv,
    summary.json and curves.png. Ctrl-C or SIGTERM stops all sessions and raises Stopped; a
    session that fails stops the others too (its error is raised)."""
    out: Path = args.out
    layer = session_layer(args.task, args.session_options)
    jobs = [SessionJob(args.task, variant, args.seed + index, args.minutes, out / SESSION_FOLDER / f"{variant}-{index}",
                       None if variant in BASELINES else
                       job_settings(args.task, variant, args.seed + index, args.minutes, layer,
                                    args.demonstration_minutes).to_dict(), args.teacher,
                       baseline_held_out(variant, layer))
            for variant in args.variants for index in range(args.sessions)]
    start = time.perf_counter()
    summaries = LocalExecutor(args.workers).run(run_session_job, jobs, on_result=stop_if_signalled)
    summaries.sort(key=lambda s: (args.variants.index(s.variant), s.seed))
    metric = task_spec(args.task).metric
    curves = {(s.variant, s.seed): session_curve(Path(s.session_dir), metric) for s in summaries}
    with open(out / "curves.csv", "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(["variant", "session", "time_s", metric])
        for s in summaries:
            for second, value in zip(*curves[(s.variant, s.seed)]):
                writer.writerow([s.variant, s.seed - args.seed, int(second), f"{value:.6f}"])
    summary = summarise_variants(summaries, curves, args.variants, metric)
    if metric != "cost":  # a cost task's summary.json is as it always was
        summary["metric"] = metric
    if args.teacher != "sim":
        summary["teacher"] = args.teacher
    summary.update(task=args.task, sessions=args.sessions, minutes=args.minutes, seed=args.seed,
                   session_options=list(args.session_options), wall_s=time.perf_counter() - start)
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    plot_curves(out / "curves.png", args.task, curves, summary, BASELINES)
    return summary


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
                        help="let --out replace an earlier evaluation in DIR")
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
        refuse_kind(args.out, "a folder for an evaluation", "--out", "curves.csv")
        check_writable(args.out, "--out")
        earlier = earlier_evaluation(args.out)
        if earlier and not args.force:
            raise ConfigError(f"--out {args.out} already holds an earlier evaluation ({', '.join(earlier)}): give "
                              "--out a new folder, or add --force to replace it")
        if earlier:  # replaced whole, so that no session folder of the earlier one is left beside the new summary
            for name in earlier:
                path = args.out / name
                shutil.rmtree(path) if path.is_dir() else path.unlink()
        args.out.mkdir(parents=True, exist_ok=True)
    except (ConfigError, CheckpointError, FolderError) as error:
        print(f"{parser.prog}: error: {error}", file=sys.stderr)
        raise SystemExit(2)
    try:
        summary = evaluate_sessions(args)
    except JobFailed as failed:
        job = failed.failure.job
        print(f"\n{parser.prog}: the {job.variant} session of seed {job.seed} failed, which stops the evaluation: "
              f"{failed.failure.error}", file=sys.stderr)
        raise SystemExit(1)
    except Stopped as stop:
        print(f"\n{parser.prog}: stopped ({stop.signal_name}) after {stop.done} of "
              f"{len(args.variants) * args.sessions} sessions: no summary written; the finished sessions' "
              f"files are in {args.out / SESSION_FOLDER} (--force starts the evaluation there again)", file=sys.stderr)
        raise SystemExit(128 + signal.Signals[stop.signal_name])  # 130, 143 or 129 (SIGHUP)
    print(json.dumps(summary, indent=2) if args.json else summary_table(summary))
    print(f"wrote {args.out / 'summary.json'} (every figure), {args.out / 'curves.csv'}, {args.out / 'curves.png'}; "
          f"each session's files in {args.out / SESSION_FOLDER}")


if __name__ == "__main__":
    main()
