"""The figures of a finished session, as summary.json holds them, the references they are measured
against, and what a session prints and writes when it ends."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from dcoach.agent import PretrainStats
from dcoach.checkpoint import Policy, save_policy
from dcoach.learners import Agent
from dcoach.session import (POLICY_FILE, SessionConfig, SessionRecord, SessionResult, TeachingSession, replay_cost,
                            replay_episodes, write_costs, write_summary)
from dcoach.session.contract import teachable


def summarise(task_name: str, agent: Agent, session: SessionConfig, period: float,
              result: SessionResult, teacher_cost: float | None, home_cost: float | None) -> dict[str, Any]:
    """The figures of a session, as written to summary.json (the references are None in the
    summaries a session keeps current while it runs; they are measured when it ends)."""
    window = result.record.window(session.final_seconds)
    step_ms = 1e3 * np.asarray(result.record.step_seconds)
    overrun_ms = [1e3 * seconds for _, seconds in result.record.overruns]
    return {
        "task": task_name,
        "variant": agent.config.variant,
        "obs": "state" if len(agent.obs_shape) == 1 else "image",
        "seed": session.seed,
        "minutes": session.minutes,
        "hz": 1.0 / period,
        "steps": result.steps,
        "corrections": result.corrections,
        "demonstration_minutes": result.record.demonstration_seconds / 60.0,
        "pretraining": agent.pretrained.to_dict() if agent.pretrained is not None else None,
        "final_cost": float(np.mean(np.asarray(result.record.cost)[window])) if result.steps else None,
        "teacher_cost": teacher_cost,
        "home_cost": home_cost,
        "wall_s": result.wall_seconds,
        "realtime_factor": result.realtime_factor,
        "step_ms_p50": float(np.percentile(step_ms, 50)) if len(step_ms) else None,
        "step_ms_p99": float(np.percentile(step_ms, 99)) if len(step_ms) else None,
        "overruns": len(overrun_ms),
        "overrun_ms_max": max(overrun_ms, default=None),
        "pacing": result.pacing,
        "ae_error": None if np.isnan(agent.ae_error) else agent.ae_error,
        "encoder_frozen": agent.encoder_frozen,
        "interrupted": result.interrupted,
        "stopped_by": result.stopped_by,
        "agent_config": agent.config.to_dict(),
    }


def success_summary(env, session: SessionConfig, record: SessionRecord) -> dict[str, Any]:
    """For tasks that end in success: the policy's success rate over the episodes that ended in the
    last session.success_seconds, the teacher's on the same seeded episodes, and the mean time to
    succeed (None where no episode did)."""
    last = record.time[-1] - session.success_seconds
    ended = [end for end in record.episode_ends if end[1] > last] or record.episode_ends[-1:]
    # A real world cannot replay the session's episodes for the teacher's reference.
    teacher = replay_episodes(env, session.seed, [end[0] for end in ended],
                              lambda obs, info: info["teacher_action"]) if teachable(env).replayable else []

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


def reference_costs(env, seed: int, record: SessionRecord, window: np.ndarray) -> tuple[float | None, float | None]:
    """(teacher, home): the mean cost of the teacher acting itself and of the arm held at home,
    over the same seeded episodes and steps as the session steps `window`; (None, None) on a real
    arm, whose world cannot replay them."""
    world = teachable(env)
    if not world.replayable:
        return None, None
    home = world.home_action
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
    if teachable(env).episodic_success:
        summary.update(success_summary(env, session, record))
    out.mkdir(parents=True, exist_ok=True)
    write_summary(out, summary)
    write_costs(out, record)
    return summary


def write_outputs(out: Path, task_name: str, summary: dict[str, Any], record: SessionRecord,
                  network: Policy, seed: int) -> None:
    """summary.json, costs.csv and policy.pt in `out`."""
    write_summary(out, summary)
    write_costs(out, record)
    save_policy(out / POLICY_FILE, network, task_name, metadata={"variant": summary["variant"], "seed": seed})


def finish_session(task_name: str, env: gym.Env, session: TeachingSession, config: SessionConfig,
                   result: SessionResult, outs: Sequence[Path]) -> dict[str, Any]:
    """Measure the references, print the summary and write the output files of a session."""
    agent = session.agent
    world = teachable(env)
    window = result.record.window(config.final_seconds)
    teacher_cost, home_cost = reference_costs(env, config.seed, result.record, window)
    summary = summarise(task_name, agent, config, world.control_period, result, teacher_cost, home_cost)
    if world.episodic_success:
        summary.update(success_summary(env, config, result.record))
    device = world.device_report()
    if device is not None:
        summary["device"] = device

    label = f"[{task_name} {agent.config.variant} seed {config.seed}]"
    references = "" if teacher_cost is None else f" (teacher {teacher_cost:.4f}, home {home_cost:.4f})"
    print(f"{label} done: final cost {summary['final_cost']:.4f}{references}, {summary['corrections']} corrections"
          f" in {summary['steps']} steps, {summary['wall_s']:.1f} s wall, realtime x{summary['realtime_factor']:.1f}")
    if summary.get("success_rate") is not None:
        teacher_rate = summary["teacher_success_rate"]
        print(f"{label} success rate {summary['success_rate']:.2f} over the last {summary['episodes_scored']} episodes"
              + ("" if teacher_rate is None else f" (teacher {teacher_rate:.2f})"))
    elif "success_rate" in summary:
        print(f"{label} no episode has ended yet: no success rate")
    if summary.get("pretraining") is not None:
        print(f"{label} {pretraining_line(summary['demonstration_minutes'], PretrainStats(**summary['pretraining']))}")
    if result.pacing is not None:
        pacing = result.pacing
        print(f"{label} real time: {pacing['overruns']} of {pacing['steps']} steps overran the "
              f"{pacing['period_ms']:.0f} ms period (longest {pacing['worst_step_ms']:.0f} ms); ran at "
              f"x{pacing['realtime_factor']:.2f} real time, {pacing['behind_s']:.1f} s behind in all")
    for out in outs:
        write_outputs(out, task_name, summary, result.record, agent.policy, session.seed)
    if outs:
        print(" and ".join(f"wrote {out}/ (summary.json, costs.csv, {POLICY_FILE})" for out in outs), flush=True)
    else:
        print(f"nothing was saved: add --out DIR to keep summary.json, costs.csv and {POLICY_FILE}, or --session DIR "
              "to keep the whole session (resumable with --resume DIR)", flush=True)
    return summary


def pretraining_line(demonstration_minutes: float, stats: PretrainStats) -> str:
    """One line on basic D-COACH's autoencoder pre-training."""
    how = "settled" if stats.settled else "not settled, stopped at the update limit"
    return (f"autoencoder pre-trained on the {demonstration_minutes:g}-min demonstration ({stats.images} images): "
            f"reconstruction error {stats.ae_error:.5f} after {stats.updates} updates ({how}); encoder frozen, "
            "the head learns from corrections")
