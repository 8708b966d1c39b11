"""The figures of a finished session, as summary.json holds them, and the references they are measured against."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from dcoach.learners import Agent
from dcoach.session import (SessionConfig, SessionRecord, SessionResult, replay_cost, replay_episodes, write_costs,
                            write_summary)


def summarise(task_name: str, agent: Agent, session: SessionConfig, control_hz: float,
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
        "hz": control_hz,
        "steps": result.steps,
        "corrections": result.corrections,
        "demonstration_minutes": result.record.demonstration_seconds / 60.0,
        "pretraining": agent.pretrained.to_dict() if getattr(agent, "pretrained", None) is not None else None,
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
                              lambda obs, info: info["teacher_action"]) if env.unwrapped.replayable else []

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
    if not env.unwrapped.replayable:
        return None, None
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
