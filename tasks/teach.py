"""The teaching command shared by every task: parse options, teach, report, record, write outputs."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from dcoach.agent import VARIANTS, AgentConfig, DCoachAgent
from dcoach.checkpoint import save_policy
from dcoach.errors import ConfigError, DCoachError
from dcoach.session import (POLICY_FILE, SessionConfig, SessionRecord, SessionResult, add_config_options,
                            config_from_args, replay_cost, replay_episodes, run_session, write_costs,
                            write_summary)
from dcoach.teachers import SimulatedTeacher, TeacherConfig
from dcoach.viz import RERUN_TARGETS, open_recorder, parse_rerun_target

TEACHERS = ("sim",)
"""Teachers available from the command line."""


def build_parser(task_name: str, env_config_cls: type, task_config_cls: type) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=f"python -m tasks.{task_name}",
        description=f"Teach the {task_name} an image-based policy with Enhanced D-COACH.")
    parser.add_argument("--teacher", required=True, choices=TEACHERS,
                        help="who corrects the policy: sim = the simulated teacher")
    parser.add_argument("--out", type=Path, default=None,
                        help="write summary.json, costs.csv and policy.pt to this folder")
    parser.add_argument("--rerun", default=None, metavar="|".join(RERUN_TARGETS),
                        help="record the session with rerun: save:PATH.rrd writes a file, spawn starts "
                             "a local viewer, serve serves a web viewer (for a remote machine)")
    parser.add_argument("--rerun-frame-every", type=int, default=10, metavar="STEPS",
                        help="log the full camera frame and the reconstruction every this many steps "
                             "(default: 10)")
    add_config_options(parser, SessionConfig, "session")
    add_config_options(parser, AgentConfig, "agent", choices={"variant": VARIANTS})
    add_config_options(parser, TeacherConfig, "simulated teacher")
    add_config_options(parser, env_config_cls, "environment")
    add_config_options(parser, task_config_cls, task_name)
    return parser


def _progress_printer(task_name: str, variant: str, seed: int, minutes: float):
    def report(sim_seconds: float, record: SessionRecord, agent: DCoachAgent, wall_seconds: float) -> None:
        recent = record.cost[-600:]
        frozen = "frozen" if agent.encoder_frozen else "training"
        ae = "  ae_error -" if np.isnan(agent.ae_error) else f"  ae_error {agent.ae_error:.5f}"
        print(f"[{task_name} {variant} seed {seed}] {sim_seconds / 60:5.1f}/{minutes:g} min"
              f"  cost {np.mean(recent):.4f}  corrections {int(np.sum(record.corrected)):5d}"
              f"{ae}  encoder {frozen}  realtime x{sim_seconds / max(wall_seconds, 1e-9):.1f}",
              flush=True)
    return report


def summarise(task_name: str, agent: DCoachAgent, session: SessionConfig, control_hz: float,
              result: SessionResult, teacher_cost: float, home_cost: float) -> dict[str, Any]:
    """The figures of a finished session, as written to summary.json."""
    window = result.record.window(session.final_seconds)
    step_ms = 1e3 * np.asarray(result.record.step_seconds)
    return {
        "task": task_name,
        "variant": agent.config.variant,
        "seed": session.seed,
        "minutes": session.minutes,
        "hz": control_hz,
        "steps": result.steps,
        "corrections": result.corrections,
        "final_cost": float(np.mean(np.asarray(result.record.cost)[window])),
        "teacher_cost": teacher_cost,
        "home_cost": home_cost,
        "wall_s": result.wall_seconds,
        "realtime_factor": result.realtime_factor,
        "step_ms_p50": float(np.percentile(step_ms, 50)),
        "step_ms_p99": float(np.percentile(step_ms, 99)),
        "ae_error": None if np.isnan(agent.ae_error) else agent.ae_error,
        "encoder_frozen": agent.encoder_frozen,
        "interrupted": result.interrupted,
        "agent_config": agent.config.to_dict(),
    }


def success_summary(env, session: SessionConfig, record: SessionRecord) -> dict[str, Any]:
    """For tasks that end in success: the policy's success rate over the episodes that ended in the
    last session.success_seconds, the teacher's on the same seeded episodes, and the mean time to
    succeed (None where no episode did)."""
    last = record.time[-1] - session.success_seconds
    ended = [end for end in record.episode_ends if end[1] > last] or record.episode_ends[-1:]
    teacher = replay_episodes(env, session.seed, [end[0] for end in ended],
                              lambda obs, info: info["teacher_action"])

    def mean_time(outcomes: list[tuple[bool, float]]) -> float | None:
        times = [seconds for success, seconds in outcomes if success]
        return float(np.mean(times)) if times else None

    policy = [(end[3], end[2]) for end in ended]
    return {
        "episodes_scored": len(ended),
        "success_rate": float(np.mean([s for s, _ in policy])) if policy else None,
        "teacher_success_rate": float(np.mean([s for s, _ in teacher])) if teacher else None,
        "mean_success_seconds": mean_time(policy),
        "teacher_mean_success_seconds": mean_time(teacher),
    }


def reference_costs(env, seed: int, record: SessionRecord, window: np.ndarray) -> tuple[float, float]:
    """(teacher, home): the mean cost of the teacher acting itself and of the arm held at home,
    over the same seeded episodes and steps as the session steps `window`."""
    home = env.unwrapped.home_action
    teacher_cost = replay_cost(env, seed, record, window, lambda obs, info: info["teacher_action"])
    home_cost = replay_cost(env, seed, record, window, lambda obs, info: home)
    return teacher_cost, home_cost


def baseline_summary(task_name: str, variant: str, env, session: SessionConfig, record: SessionRecord,
                     wall_seconds: float, out: Path) -> dict[str, Any]:
    """The summary of a session that was not taught by D-COACH (DDPG, or a fixed policy), with
    the same figures as a teaching session's; summary.json and costs.csv are written to `out`."""
    window = record.window(session.final_seconds)
    teacher_cost, home_cost = reference_costs(env, session.seed, record, window)
    summary = {"task": task_name, "variant": variant, "seed": session.seed, "minutes": session.minutes,
               "steps": len(record.time), "corrections": 0,
               "final_cost": float(np.mean(np.asarray(record.cost)[window])),
               "teacher_cost": teacher_cost, "home_cost": home_cost, "wall_s": wall_seconds,
               "realtime_factor": record.time[-1] / wall_seconds}
    if getattr(env.unwrapped.task, "episodic_success", False):
        summary.update(success_summary(env, session, record))
    out.mkdir(parents=True, exist_ok=True)
    write_summary(out, summary)
    write_costs(out, record)
    return summary


def finish_session(task_name: str, env, agent: DCoachAgent, session: SessionConfig, control_hz: float,
                   result: SessionResult, out: Path | None) -> dict[str, Any]:
    """Measure the references, print the summary and write the --out files of a finished session."""
    window = result.record.window(session.final_seconds)
    teacher_cost, home_cost = reference_costs(env, session.seed, result.record, window)
    summary = summarise(task_name, agent, session, control_hz, result, teacher_cost, home_cost)
    if getattr(env.unwrapped.task, "episodic_success", False):
        summary.update(success_summary(env, session, result.record))
    env.close()

    print(f"[{task_name} {agent.config.variant} seed {session.seed}] done: final cost {summary['final_cost']:.4f}"
          f" (teacher {teacher_cost:.4f}, home {home_cost:.4f}), {summary['corrections']} corrections"
          f" in {summary['steps']} steps, {summary['wall_s']:.1f} s wall, realtime x{summary['realtime_factor']:.1f}")
    if "success_rate" in summary:
        print(f"[{task_name} {agent.config.variant} seed {session.seed}] success rate {summary['success_rate']:.2f}"
              f" over the last {summary['episodes_scored']} episodes (teacher {summary['teacher_success_rate']:.2f})")
    if out is not None:
        write_summary(out, summary)
        write_costs(out, result.record)
        save_policy(out / POLICY_FILE, agent.network, task_name,
                    metadata={"variant": agent.config.variant, "seed": session.seed})
        print(f"wrote {out / 'summary.json'}, {out / 'costs.csv'}, {out / POLICY_FILE}")
    return summary


def run_teaching_command(task_name: str, make_env: Callable[..., Any], env_config_cls: type,
                         task_config_cls: type, argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Parse `argv`, teach a policy on the task, print progress and a summary, write --out files.

    Bad options exit with status 2 and a message naming what is allowed.
    """
    parser = build_parser(task_name, env_config_cls, task_config_cls)
    args = parser.parse_args(argv)
    try:
        session = config_from_args(SessionConfig, args)
        agent_config = config_from_args(AgentConfig, args)
        teacher_config = config_from_args(TeacherConfig, args)
        env_config = config_from_args(env_config_cls, args)
        task_config = config_from_args(task_config_cls, args)
        rerun_target = parse_rerun_target(args.rerun) if args.rerun is not None else None
        if args.rerun_frame_every < 1:
            raise ConfigError(f"--rerun-frame-every must be >= 1 step, got {args.rerun_frame_every}")
    except DCoachError as error:
        parser.error(str(error))
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)

    torch.set_num_threads(session.threads)
    env = make_env(config=env_config, task=task_config)
    rng = np.random.default_rng(session.seed)
    agent = DCoachAgent(env.observation_space.shape, env.action_space.shape[0], agent_config,
                        seed=int(rng.integers(2**31)))
    teacher = SimulatedTeacher(teacher_config, np.random.default_rng(rng.integers(2**31)))
    progress = None if session.quiet else _progress_printer(task_name, agent_config.variant, session.seed,
                                                             session.minutes)
    recorder = (open_recorder(rerun_target, env.unwrapped, frame_every=args.rerun_frame_every)
                if rerun_target is not None else None)
    completed = False
    try:
        result = run_session(env, agent, teacher, session, progress, observers=[recorder] if recorder else [])
        if result.steps == 0:
            env.close()
            print(f"[{task_name}] interrupted before the first step: nothing to write", file=sys.stderr)
            raise SystemExit(130)
        if result.interrupted:
            print(f"[{task_name}] interrupted after {result.simulated_seconds / 60:.2f} simulated minutes: "
                  "writing what was done", file=sys.stderr)
        summary = finish_session(task_name, env, agent, session, env_config.control_hz, result, args.out)
        completed = True
    finally:
        if recorder is not None:
            recorder.close(keep_serving=completed)  # a served recording stays up until Ctrl-C
    return summary


def main_for(task_name: str, make_env, env_config_cls, task_config_cls) -> Callable[[], None]:
    """A `main()` for a task module."""
    def main(argv: Sequence[str] | None = None) -> None:
        try:
            summary = run_teaching_command(task_name, make_env, env_config_cls, task_config_cls, argv)
        except KeyboardInterrupt:  # outside the session loop, e.g. while building the env
            print("interrupted", file=sys.stderr)
            raise SystemExit(130)
        if summary["interrupted"]:
            raise SystemExit(130)
    return main
