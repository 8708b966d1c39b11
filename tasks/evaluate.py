"""Measure learning the way the paper did: several teaching sessions per variant, cost against
teacher time, against the teacher's and the home pose's levels.

    python -m tasks.evaluate --task reacher|pusher --variants A B C basic coach --sessions 7 --minutes 15
                             --out DIR [--workers W] [--seed S] [--demonstration-minutes M]
                             [-- SESSION OPTIONS]
    python -m tasks.evaluate --task reacher --policy PATH [--episodes N] [--seed S]

Writes DIR/curves.csv (variant, session, simulated second, cost averaged over that second),
DIR/summary.json (per variant: median final cost with the interval holding the central 60% of
sessions, simulated minutes to reach 95% of the final improvement over the home cost, the
teacher minutes to reach 3x, 2x and 1.5x the teacher's cost (the paper's human effort), corrections,
success rate for the pusher; the teacher's and home references) and DIR/curves.png (the cost
curves, and a bar chart of the teacher minutes to those levels).

Options after `--` go to every teaching session (not to the ddpg, teacher and home baselines), as
`python -m tasks.TASK` takes them: `-- --error-magnitude 0.4 --dead-zone 0.02` evaluates those
settings; summary.json keeps them. The options this script sets itself are refused there.

Teacher time is the session's whole simulated time: basic D-COACH's demonstration counts in it
(its curve starts after the demonstration); COACH runs on the state observation (--obs state).
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import io
import json
import math
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

import numpy as np

from dcoach.agent import VARIANTS, AgentConfig
from dcoach.errors import CheckpointError, ConfigError
from dcoach.session.cli_config import CommandParser
from dcoach.session.loop import on_stop_signals
from dcoach.tasks import TASKS, task_spec

BASELINES = ("ddpg", "teacher", "home")
"""Variants that are not D-COACH: stable-baselines3's DDPG on the negative cost (tasks/ddpg.py),
and the reference levels: the teacher acting itself, and the arm held at home."""


SESSION_FOLDER = "sessions"


def run_reference_job(task: str, variant: str, seed: int, minutes: float, out: Path) -> dict[str, Any]:
    """The teacher's or the home pose's session: the same seeded episodes, no learning."""
    from dcoach.session import SessionConfig, run_fixed_policy
    from tasks.summaries import baseline_summary
    env = task_spec(task).make_env()
    home = env.home_action
    policies = {"teacher": lambda obs, info: info["teacher_action"], "home": lambda obs, info: home}
    session = SessionConfig(minutes=minutes, seed=seed)
    start = time.perf_counter()
    record = run_fixed_policy(env, seed, session.seconds, policies[variant])
    summary = baseline_summary(task, variant, env, session, record, time.perf_counter() - start, out)
    if variant == "teacher" and "teacher_success_rate" in summary:
        summary["success_rate"] = summary["teacher_success_rate"]
    env.close()
    return summary


VARIANT_OPTIONS = {"coach": ["--obs", "state"]}
"""Options a variant's sessions take beside the shared ones: COACH learns on the state."""


EVALUATION_OPTIONS = ("--teacher", "--variant", "--seed", "--minutes", "--out", "--session", "--resume",
                      "--torch-threads", "--quiet", "--demonstration-minutes", "--backend", "--keyboard")
"""Session options this script sets itself (or that a batch of simulated sessions cannot take)."""


def split_session_options(argv: list[str]) -> tuple[list[str], list[str]]:
    """The command line -> (this script's options, the options after '--' for every session)."""
    if "--" not in argv:
        return argv, []
    index = argv.index("--")
    return argv[:index], argv[index + 1:]


def check_session_options(task: str, variants: list[str], options: list[str]) -> None:
    """Raise ConfigError unless `options` are valid options of `python -m tasks.TASK` for every
    taught variant and none of them is one this script sets itself."""
    refused = sorted({o.split("=")[0] for o in options if o.split("=")[0] in EVALUATION_OPTIONS})
    if refused:
        raise ConfigError(f"session option(s) {', '.join(refused)} are set by the evaluation itself; after '--' "
                          "give only the settings to evaluate (for example --error-magnitude 0.4)")
    from dcoach.errors import DCoachError
    from tasks.settings import build_parser, settings_from_args
    spec = task_spec(task)
    parser = build_parser(spec)
    for variant in (v for v in variants if v not in BASELINES):
        errors = io.StringIO()
        try:
            with contextlib.redirect_stderr(errors):
                args = parser.parse_args(["--teacher", "sim", "--variant", variant,
                                          *VARIANT_OPTIONS.get(variant, []), *options])
            settings_from_args(args, spec).check()
        except SystemExit:
            lines = errors.getvalue().strip().splitlines()
            raise ConfigError(f"bad session options after '--' ({' '.join(options)}): "
                              f"{lines[-1] if lines else 'invalid'}") from None
        except DCoachError as error:
            raise ConfigError(f"session options after '--' ({' '.join(options)}) are not valid for variant "
                              f"{variant}: {error}") from None


def run_session_job(job: tuple[str, str, int, float, Path, float, tuple[str, ...]]) -> dict[str, Any]:
    """One teaching session in a worker process; returns its summary."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    task, variant, seed, minutes, out, demonstration_minutes, session_options = job
    from tasks.teach import run_teaching_command
    if variant in BASELINES:
        if variant == "ddpg":
            from tasks.ddpg import run_ddpg
            summary = run_ddpg(task, task_spec(task).make_env, seed, minutes, out)
        else:
            summary = run_reference_job(task, variant, seed, minutes, out)
        summary["session_dir"] = str(out)
        return summary
    argv = ["--teacher", "sim", "--quiet", "--torch-threads", "1", "--variant", variant, "--seed", str(seed),
            "--minutes", str(minutes), "--out", str(out), *VARIANT_OPTIONS.get(variant, [])]
    if variant == "basic":
        argv += ["--demonstration-minutes", str(demonstration_minutes)]
    argv += list(session_options)
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # the progress bar is the only output
            summary = run_teaching_command(task, argv)
    except SystemExit as stop:  # a worker that exits would hang the pool: fail the evaluation instead
        raise RuntimeError(f"the {variant} session of seed {seed} exited with status {stop.code}") from None
    summary["session_dir"] = str(out)
    return summary


def per_second(costs_csv: Path) -> tuple[np.ndarray, np.ndarray]:
    """A session's costs.csv -> (second s (n,), mean cost over [s - 1, s) (n,)), in teacher time;
    the steps of a demonstration (basic D-COACH) are left out, so its curve starts after it."""
    with open(costs_csv) as stream:
        rows = [row for row in csv.DictReader(stream) if row.get("demonstration", "0") != "1"]
    times = np.array([float(r["time_s"]) for r in rows])
    costs = np.array([float(r["cost"]) for r in rows])
    seconds = np.ceil(times - 1e-9).astype(int)
    edges = np.unique(seconds)
    means = np.array([costs[seconds == s].mean() for s in edges])
    return edges, means


SMOOTHING_SECONDS = 30
"""The plot shows each session's cost as a running mean over this many simulated seconds."""


def trailing_mean(values: np.ndarray, window: int) -> np.ndarray:
    """Mean of the last `window` values at each index (fewer at the start), same length."""
    sums = np.cumsum(np.insert(np.asarray(values, dtype=float), 0, 0.0))
    counts = np.minimum(np.arange(1, len(values) + 1), window)
    return (sums[1:] - sums[np.arange(len(values)) + 1 - counts]) / counts


def minutes_to_95(seconds: np.ndarray, costs: np.ndarray, home: float, final: float) -> float | None:
    """Simulated minutes until the running mean of the cost over SMOOTHING_SECONDS first reaches
    95% of the session's final improvement over the home cost; None if it never improved."""
    if final >= home:
        return None
    smooth = trailing_mean(costs, SMOOTHING_SECONDS)[SMOOTHING_SECONDS - 1:] if len(costs) >= SMOOTHING_SECONDS \
        else trailing_mean(costs, len(costs))[-1:]
    offset = len(costs) - len(smooth)
    level = home - 0.95 * (home - final)
    reached = np.flatnonzero(smooth <= level)
    return float(seconds[reached[0] + offset]) / 60.0 if len(reached) else None


COST_LEVELS = (3.0, 2.0, 1.5)
"""Multiples of the teacher's cost whose teacher time to reach is reported (the human effort)."""


def minutes_to_level(seconds: np.ndarray, costs: np.ndarray, level: float) -> float | None:
    """Teacher minutes until the running mean of the cost over SMOOTHING_SECONDS first is at or
    below `level` (the first full window; a curve shorter than a window counts as one window);
    None if it never is."""
    if len(costs) == 0:
        return None
    window = min(SMOOTHING_SECONDS, len(costs))
    smooth = trailing_mean(costs, window)[window - 1:]
    reached = np.flatnonzero(smooth <= level)
    return float(seconds[reached[0] + window - 1]) / 60.0 if len(reached) else None


def effort_figures(minutes: list[float | None]) -> dict[str, Any]:
    """Median and 20th-80th percentiles of the minutes to a level over sessions, a session that
    never reached it counting as infinitely slow (so a figure is None when too few reached it)."""
    array = np.array([math.inf if m is None else m for m in minutes], dtype=float)

    with np.errstate(invalid="ignore"):
        median, low, high = np.median(array), np.percentile(array, 20), np.percentile(array, 80)

    def figure(value: float) -> float | None:
        return float(value) if math.isfinite(value) else None
    return {"median": figure(median), "low": figure(low), "high": figure(high),
            "sessions_reaching": int(np.sum(np.isfinite(array)))}


def central(values: list[float]) -> dict[str, float]:
    """Median and the interval holding the central 60% (20th to 80th percentiles)."""
    array = np.asarray(values, dtype=float)
    return {"median": float(np.median(array)), "low": float(np.percentile(array, 20)),
            "high": float(np.percentile(array, 80))}


def summarise_variants(summaries: list[dict], curves: dict[tuple[str, int], tuple[np.ndarray, np.ndarray]],
                       variants: list[str]) -> dict:
    """summary.json's figures from the sessions' summaries and per-second cost curves."""
    result: dict[str, Any] = {"variants": {}}
    for variant in variants:
        rows = [s for s in summaries if s["variant"] == variant]
        speeds = [minutes_to_95(*curves[(variant, s["seed"])], s["home_cost"], s["final_cost"]) for s in rows]
        entry = {
            "sessions": len(rows),
            "final_cost": central([s["final_cost"] for s in rows]),
            "minutes_to_95_percent": central([m for m in speeds if m is not None]) if any(
                m is not None for m in speeds) else None,
            "sessions_without_improvement": sum(m is None for m in speeds),
            "teacher_minutes_to": {
                f"{factor:g}x_teacher": effort_figures([minutes_to_level(*curves[(variant, s["seed"])],
                                                                         factor * s["teacher_cost"]) for s in rows])
                for factor in COST_LEVELS},
            "demonstration_minutes": central([s.get("demonstration_minutes", 0.0) for s in rows]),
            "corrections": central([s["corrections"] for s in rows]),
            "realtime_factor": central([s["realtime_factor"] for s in rows]),
        }
        if all("success_rate" in s for s in rows):
            entry["success_rate"] = central([s["success_rate"] for s in rows])
        result["variants"][variant] = entry
    result["teacher_cost"] = central([s["teacher_cost"] for s in summaries])
    result["home_cost"] = central([s["home_cost"] for s in summaries])
    if any("teacher_success_rate" in s for s in summaries):
        result["teacher_success_rate"] = central([s["teacher_success_rate"] for s in summaries
                                                  if "teacher_success_rate" in s])
    return result


def plot_curves(path: Path, task: str, curves: dict, summary: dict) -> None:
    """The cost curves (left: the median over sessions, as the summary's figures, with the central
    60% as a band) and the teacher minutes to reach the COST_LEVELS (right; a level that the median
    session never reached gets no bar but a mark saying so)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    figure, (axis, bars) = plt.subplots(1, 2, figsize=(13, 5.5), gridspec_kw={"width_ratios": [3, 2]})
    for variant in summary["variants"]:
        series = [(seconds, costs) for (v, _), (seconds, costs) in sorted(curves.items()) if v == variant]
        # Sessions of a variant share their time axis (a demonstration of the same length).
        common = series[0][0]
        for seconds, _ in series[1:]:
            common = np.intersect1d(common, seconds)
        stack = np.stack([trailing_mean(costs[np.isin(seconds, common)], SMOOTHING_SECONDS)
                          for seconds, costs in series])
        minutes = common / 60.0
        axis.plot(minutes, np.median(stack, axis=0), label=f"{variant} (median of {len(series)})")
        axis.fill_between(minutes, np.percentile(stack, 20, axis=0), np.percentile(stack, 80, axis=0), alpha=0.2)
    axis.axhline(summary["teacher_cost"]["median"], color="k", linestyle="--", label="teacher")
    axis.axhline(summary["home_cost"]["median"], color="grey", linestyle=":", label="home pose")
    axis.set_yscale("log")
    after = " (basic: after its demonstration)" if "basic" in summary["variants"] else ""
    axis.set_xlabel(f"teacher time [simulated min]{after}")
    axis.set_ylabel("cost (image distance / diagonal), log scale")
    axis.set_title(f"{task}: cost while teaching ({SMOOTHING_SECONDS} s running mean; band: central 60%)",
                   fontsize=10)
    # Below the plot, so that it covers no curve and no reference line.
    axis.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=4, fontsize=8, frameon=False)

    taught = [v for v in summary["variants"] if v not in BASELINES]
    width = 0.8 / max(1, len(taught))
    levels = [f"{factor:g}x_teacher" for factor in COST_LEVELS]
    for index, variant in enumerate(taught):
        figures = [summary["variants"][variant]["teacher_minutes_to"][level] for level in levels]
        x = np.arange(len(levels)) + (index - (len(taught) - 1) / 2) * width
        heights = [f["median"] if f["median"] is not None else 0.0 for f in figures]
        drawn = bars.bar(x, heights, width, label=variant)
        for position, f in zip(x, figures):
            if f["median"] is None:
                bars.plot(position, 0, marker="x", color=drawn.patches[0].get_facecolor(), markersize=8)
                bars.text(position, 0, f"not reached\n({f['sessions_reaching']} of {summary['sessions']})",
                          ha="center", va="bottom", fontsize=7, rotation=90)
    bars.set_xticks(np.arange(len(levels)), [f"{factor:g}x teacher cost" for factor in COST_LEVELS])
    bars.set_ylabel("teacher minutes to reach (median of sessions)")
    bars.set_ylim(0, max(1.0, float(summary.get("minutes") or 1.0)))
    bars.set_title("human effort: teacher time to reach a cost level", fontsize=10)
    if taught:
        bars.legend(loc="upper left", fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def summary_table(summary: dict) -> str:
    """The evaluation's figures as a short table for the terminal (summary.json has them all)."""
    has_success = any("success_rate" in entry for entry in summary["variants"].values())
    header = f"{'variant':<9}{'final cost':>11}  {'central 60%':<17}{'min to 95%':>11}" + (
        f"{'success':>9}" if has_success else "")
    lines = [header]
    for variant, entry in summary["variants"].items():
        final, speed = entry["final_cost"], entry["minutes_to_95_percent"]
        line = (f"{variant:<9}{final['median']:>11.4f}  {final['low']:.4f}-{final['high']:<10.4f}"
                f"{'-' if speed is None else format(speed['median'], '.1f'):>11}")
        if has_success:
            rate = entry.get("success_rate")
            line += f"{'-' if rate is None else format(rate['median'], '.2f'):>9}"
        lines.append(line)
    lines.append(f"references: teacher {summary['teacher_cost']['median']:.4f}, home pose "
                 f"{summary['home_cost']['median']:.4f}; {summary['sessions']} sessions a variant of "
                 f"{summary['minutes']:g} min, {summary['wall_s']:.0f} s wall")
    return "\n".join(lines)


def progress_bar(done: int, total: int, start: float) -> None:
    width = 30
    filled = int(width * done / total)
    print(f"\r[{'#' * filled}{'-' * (width - filled)}] {done}/{total} sessions, {time.perf_counter() - start:.0f} s",
          end="" if done < total else "\n", flush=True)


class EvaluationStopped(Exception):
    """SIGINT or SIGTERM stopped an evaluation; `signal_name` says which, `done` how many sessions
    had finished."""

    def __init__(self, signal_name: str, done: int):
        super().__init__(f"stopped by {signal_name} after {done} sessions")
        self.signal_name, self.done = signal_name, done


class _Signalled(Exception):
    """SIGINT or SIGTERM arrived in the main process while sessions ran."""

    def __init__(self, signal_name: str):
        super().__init__(signal_name)
        self.signal_name = signal_name


def _raise_signalled(signal_name: str) -> None:
    raise _Signalled(signal_name)


def kill_workers() -> None:
    """Kill the worker processes. Asking them to stop would not do: the session in a worker treats
    SIGTERM as "stop and save", and the worker then takes the next job."""
    for child in multiprocessing.active_children():
        child.kill()
    for child in multiprocessing.active_children():
        child.join()


def evaluate_sessions(args: argparse.Namespace) -> dict:
    """Run every session of every variant in a pool of workers; write curves.csv, summary.json
    and curves.png. Ctrl-C or SIGTERM stops all sessions and raises EvaluationStopped; a session
    that fails stops the others too (its error is raised)."""
    out: Path = args.out
    jobs = [(args.task, variant, args.seed + index, args.minutes, out / SESSION_FOLDER / f"{variant}-{index}",
             args.demonstration_minutes, tuple(args.session_options))
            for variant in args.variants for index in range(args.sessions)]
    start = time.perf_counter()
    summaries = []
    progress_bar(0, len(jobs), start)
    # concurrent.futures, not multiprocessing.Pool: a Pool whose worker was killed while it waited
    # for a job can hang for ever on shutdown (the queue's lock dies with it).
    executor = ProcessPoolExecutor(args.workers, mp_context=multiprocessing.get_context("spawn"))
    try:
        with on_stop_signals(_raise_signalled):
            for future in as_completed([executor.submit(run_session_job, job) for job in jobs]):
                summary = future.result()
                if summary.get("stopped_by") in ("SIGINT", "SIGTERM"):  # sent to the workers alone
                    raise _Signalled(summary["stopped_by"])
                summaries.append(summary)
                progress_bar(len(summaries), len(jobs), start)
    except BaseException as error:
        kill_workers()
        executor.shutdown(wait=True, cancel_futures=True)
        if isinstance(error, _Signalled):
            raise EvaluationStopped(error.signal_name, len(summaries)) from None
        raise
    executor.shutdown()
    summaries.sort(key=lambda s: (args.variants.index(s["variant"]), s["seed"]))
    curves = {(s["variant"], s["seed"]): per_second(Path(s["session_dir"]) / "costs.csv") for s in summaries}
    with open(out / "curves.csv", "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(["variant", "session", "time_s", "cost"])
        for s in summaries:
            for second, cost in zip(*curves[(s["variant"], s["seed"])]):
                writer.writerow([s["variant"], s["seed"] - args.seed, int(second), f"{cost:.6f}"])
    summary = summarise_variants(summaries, curves, args.variants)
    summary.update(task=args.task, sessions=args.sessions, minutes=args.minutes, seed=args.seed,
                   session_options=list(args.session_options), wall_s=time.perf_counter() - start)
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    plot_curves(out / "curves.png", args.task, curves, summary)
    return summary


def evaluate_policy(args: argparse.Namespace) -> dict:
    """A saved policy acting alone (no learning) over held-out episodes."""
    from dcoach import load_policy
    from dcoach.session import held_out_performance
    spec = task_spec(args.task)
    network, metadata = load_policy(args.policy, task=args.task)
    # A policy of a state (D,) acts on the state observation.
    env = spec.make_env(config=spec.env_config(obs="state" if len(network.obs_shape) == 1 else "image"))
    if tuple(env.observation_space.shape) != tuple(network.obs_shape):
        raise CheckpointError(f"{args.policy} expects images of shape {network.obs_shape}, the {args.task} "
                              f"gives {env.observation_space.shape}")
    mean_cost, success_rate = held_out_performance(env, network.act, args.episodes, args.seed)
    env.close()
    result = {"task": args.task, "policy": str(args.policy), "episodes": args.episodes,
              "mean_cost": mean_cost, **{k: v for k, v in metadata.items() if k != "task"}}
    if success_rate is not None:
        result["success_rate"] = success_rate
    return result


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(prog="python -m tasks.evaluate", description=__doc__,
                           short_usage="--task TASK (--out DIR [--variants V ...] | --policy PATH) [options] "
                                       "[-- SESSION OPTIONS]",
                           formatter_class=argparse.RawDescriptionHelpFormatter,
                           epilog="The figures and how they are measured: docs/evaluation.md.")
    parser.add_argument("--task", required=True, help=f"one of {', '.join(TASKS)}")
    parser.add_argument("--variants", nargs="+", default=["A", "B", "C"],
                        help=f"of {', '.join(VARIANTS + BASELINES)} (default: A B C)")
    parser.add_argument("--sessions", type=int, default=7, help="teaching sessions per variant (default: %(default)s)")
    parser.add_argument("--minutes", type=float, default=15.0,
                        help="simulated teacher minutes per session (default: %(default)s)")
    parser.add_argument("--out", type=Path, help="folder for summary.json, curves.csv, curves.png and the sessions")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                        help="sessions run in parallel, one PyTorch thread each (default: one per core, %(default)s)")
    parser.add_argument("--seed", type=int, default=0,
                        help="session i of every variant uses seed S + i (default: %(default)s)")
    parser.add_argument("--demonstration-minutes", type=float, default=AgentConfig.demonstration_minutes,
                        help="basic: the demonstration's share of --minutes (default: %(default)s)")
    parser.add_argument("--policy", type=Path, help="evaluate this checkpoint without learning")
    parser.add_argument("--episodes", type=int, default=10, help="held-out episodes for --policy (default: %(default)s)")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON instead of a table")
    own, session_options = split_session_options(sys.argv[1:] if argv is None else list(argv))
    args = parser.parse_args(own)
    args.session_options = session_options
    try:
        task_spec(args.task)
        unknown = [v for v in args.variants if v not in VARIANTS + BASELINES]
        if unknown:
            raise ConfigError(f"unknown variant(s) {', '.join(unknown)}; allowed: {', '.join(VARIANTS + BASELINES)}")
        if args.sessions < 1 or args.workers < 1 or args.episodes < 1 or not args.minutes > 0:
            raise ConfigError("--sessions, --workers, --episodes and --minutes must be positive")
        if "basic" in args.variants and not 0 < args.demonstration_minutes < args.minutes:
            raise ConfigError(f"--demonstration-minutes {args.demonstration_minutes:g} must lie between 0 and "
                              f"--minutes {args.minutes:g}: basic's demonstration is part of its teacher time")
        check_session_options(args.task, args.variants, session_options)
        if args.policy is not None:
            result = evaluate_policy(args)
            if args.json:
                print(json.dumps(result, indent=2))
                return
            success = "" if "success_rate" not in result else f", success rate {result['success_rate']:.2f}"
            print(f"{args.policy}: mean cost {result['mean_cost']:.4f} over {result['episodes']} held-out episodes"
                  f"{success} ({result['kind']}, variant {result.get('variant', '?')})")
            return
        if args.out is None:
            raise ConfigError("--out DIR is needed to evaluate teaching sessions")
        args.out.mkdir(parents=True, exist_ok=True)
    except (ConfigError, CheckpointError) as error:
        print(f"{parser.prog}: error: {error}", file=sys.stderr)
        raise SystemExit(2)
    try:
        summary = evaluate_sessions(args)
    except EvaluationStopped as stop:
        print(f"\n{parser.prog}: stopped ({stop.signal_name}) after {stop.done} of "
              f"{len(args.variants) * args.sessions} sessions: no summary written; the finished sessions' "
              f"files are in {args.out / SESSION_FOLDER}", file=sys.stderr)
        raise SystemExit(130 if stop.signal_name == "SIGINT" else 143)
    print(json.dumps(summary, indent=2) if args.json else summary_table(summary))
    print(f"wrote {args.out / 'summary.json'} (every figure), {args.out / 'curves.csv'}, {args.out / 'curves.png'}; "
          f"each session's files in {args.out / SESSION_FOLDER}")


if __name__ == "__main__":
    main()
