"""What a teaching session prints and writes when it ends (its figures: dcoach.session.summary)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from dcoach.agent import AgentConfig, PretrainStats
from dcoach.checkpoint import Policy, save_policy
from dcoach.session import POLICY_FILE, SessionRecord, SessionResult, TeachingSession, steps_file, write_steps, write_summary
from dcoach.session.config import SessionConfig
from dcoach.session.contract import teachable
from dcoach.session.held_out import HELD_OUT_FILE, HeldOutEpisode, curve_points, write_held_out
from dcoach.session.summary import SessionSummary, reference_costs, return_figures, success_figures, summarise
from dcoach.registry import task_spec
from dcoach.session.settings import SessionSettings


def write_baseline(out: Path, summary: SessionSummary, record: SessionRecord) -> None:
    """summary.json and costs.csv (rewards.csv for a return) of a session not taught by D-COACH, in `out`."""
    out.mkdir(parents=True, exist_ok=True)
    write_summary(out, summary.to_dict())
    write_steps(out, record, summary.metric)


def write_outputs(out: Path, summary: SessionSummary, record: SessionRecord, network: Policy) -> None:
    """summary.json, costs.csv (rewards.csv for a return) and policy.pt in `out`."""
    write_summary(out, summary.to_dict())
    write_steps(out, record, summary.metric)
    save_policy(out / POLICY_FILE, network, summary.task, metadata={"variant": summary.variant, "seed": summary.seed})


def freezing_rule(config: AgentConfig) -> str:
    """The encoder's freezing rule as the session ran it, in words."""
    if not config.spec.network:
        return "no encoder"
    if config.spec.demonstrates:
        return "encoder pre-trained as an autoencoder on the demonstration's images, then fixed (the head alone learns)"
    if not config.spec.uses_autoencoder:
        return "no autoencoder, never frozen"
    if not config.spec.freezes:
        return "encoder never frozen"
    if not config.freezes_encoder:
        return "encoder never frozen (epsilon 0)"
    when = (f"decided every {config.ae_check_interval} steps" if config.ae_check_interval
            else "decided after every batch update")
    return (f"encoder frozen while the mean reconstruction error of the last {config.ae_window} batch updates is "
            f"below epsilon {config.ae_threshold:g} ({when})")


def learner_options(config: AgentConfig) -> str:
    """How often the network learns from its buffer, its credit assignment, label margin and the
    encoder options it ran with, in words ('' without a network)."""
    if not config.spec.network:
        return ""
    every = "every step" if config.replay_interval == 1 else f"every {config.replay_interval} steps"
    options = [f"a batch update {every}"]
    if config.credit_window:
        options.append(f"each correction credited to the steps {config.credit_start:g}-{config.credit_window:g} s before it")
    if config.label_margin:
        options.append(f"labels kept {config.label_margin:.0%} of the half-range inside the action bounds")
    if config.random_shift:
        options.append(f"batch images shifted by up to {config.random_shift} pixels (DrQ)")
    if config.network.encoder_output == "keypoints":
        options.append("head on the latent's keypoints (spatial softmax)")
    return "".join(f", {option}" for option in options)


def finish_session(task_name: str, env: gym.Env, session: TeachingSession, settings: SessionSettings,
                   result: SessionResult, outs: Sequence[Path], recording: Path | None = None) -> SessionSummary:
    """Measure the references, print the summary and write the output files of a session
    (`recording`: the rerun file the session is recorded to, if any)."""
    agent, config = session.agent, settings.session
    metric = task_spec(task_name).metric
    world = teachable(env)
    window = result.record.window(config.final_seconds)
    teacher_cost = home_cost = returns = None
    if metric == "return":
        returns = return_figures(env, config, result.record)
    else:
        teacher_cost, home_cost = reference_costs(env, config.seed, result.record, window)
    held_out = held_out_episodes(env, session, config)
    summary = summarise(task_name, agent, config, world.control_period, result, teacher_cost, home_cost,
                        preset=settings.preset, settings=settings.resolved(), metric=metric, returns=returns).replace(
        success=success_figures(env, config, result.record) if world.episodic_success else None,
        device=world.device_report(), **held_out_figures(held_out, config, metric))

    label = f"[{task_name} {agent.config.variant} seed {config.seed}]"
    if returns is None:
        references = "" if teacher_cost is None else f" (teacher {teacher_cost:.4f}, home {home_cost:.4f})"
        figure = f"final cost {summary.final_cost:.4f}{references}"
    elif returns.final_return is None:
        figure = "no episode has ended yet: no final return"
    else:
        references = ("" if returns.teacher_return is None else
                      f" (teacher {returns.teacher_return:.1f}, home {returns.home_return:.1f})")
        figure = f"final return {returns.final_return:.1f} over {returns.return_episodes} episodes{references}"
    print(f"{label} done: {figure}, {summary.corrections} corrections"
          f" in {summary.steps} steps, {summary.wall_s:.1f} s wall, realtime x{summary.realtime_factor:.1f}")
    if not config.quiet:
        title, variant = agent.config.spec.title, agent.config.variant
        method = title if title.endswith(variant) else f"{title} ({variant})"
        print(f"{label} ran: preset {settings.preset}, {method}, {freezing_rule(agent.config)}"
              f"{learner_options(agent.config)}")
    success = summary.success
    if success is not None and success.success_rate is not None:
        teacher_rate = success.teacher_success_rate
        print(f"{label} success rate {success.success_rate:.2f} over the last {success.episodes_scored} episodes"
              + ("" if teacher_rate is None else f" (teacher {teacher_rate:.2f})"))
    elif success is not None:
        print(f"{label} no episode has ended yet: no success rate")
    if summary.frozen_fraction is not None and agent.config.spec.freezes:
        first = "never" if summary.first_frozen_minutes is None else f"first at {summary.first_frozen_minutes:.1f} min"
        print(f"{label} encoder frozen {100 * summary.frozen_fraction:.0f}% of the steps ({first}, "
              f"{summary.unfreezes} unfreezes)")
    if agent.config.intervenes and summary.steps:
        print(f"{label} the teacher was in control for {100 * summary.corrections / summary.steps:.0f}% of the steps"
              + ("" if summary.held_out_episodes else "; their costs are the teacher's: --held-out-episodes N scores "
                 "the policy alone"))
    if summary.held_out_episodes:
        figure = (f"mean return {summary.held_out_return:.1f}" if summary.held_out_return is not None else
                  f"mean cost {summary.held_out_cost:.4f}")
        print(f"{label} the policy alone over {summary.held_out_episodes} held-out episodes: {figure}")
    if summary.held_out_curve:
        print(f"{label} the policy alone over time: " + ", ".join(
            f"{point['minute']:g} min {point[metric]:.{4 if metric == 'cost' else 1}f}" for point in summary.held_out_curve))
    if summary.pretraining is not None:
        print(f"{label} {pretraining_line(summary.demonstration_minutes, PretrainStats(**summary.pretraining))}")
    if result.pacing is not None:
        pacing = result.pacing
        print(f"{label} real time: {pacing['overruns']} of {pacing['steps']} steps overran the "
              f"{pacing['period_ms']:.0f} ms period (longest {pacing['worst_step_ms']:.0f} ms); ran at "
              f"x{pacing['realtime_factor']:.2f} real time, {pacing['behind_s']:.1f} s behind in all")
    for out in outs:
        write_outputs(out, summary, result.record, agent.policy)
        if summary.held_out_curve:
            write_held_out(out, held_out, metric)
    steps = steps_file(metric) + (f", {HELD_OUT_FILE}" if summary.held_out_curve else "")
    if outs:
        print(" and ".join(f"wrote {out}/ (summary.json, {steps}, {POLICY_FILE})" for out in outs), flush=True)
    elif not config.quiet:
        kept = "nothing was saved" if recording is None else f"only the recording {recording} was saved"
        print(f"{kept}: add --out DIR to keep summary.json, {steps} and {POLICY_FILE}, or --session DIR "
              "to keep the whole session (resumable with --resume DIR)", flush=True)
    return summary


def held_out_episodes(env: gym.Env, session: TeachingSession, config: SessionConfig) -> list[HeldOutEpisode]:
    """The held-out episodes of the session's policy alone: the final policy's, and with
    config.held_out_every those of each snapshot before it, in a world that can run them
    unattended (simulation); [] otherwise."""
    if not config.held_out_episodes or not teachable(env).replayable:
        return []
    return session.snapshots.curve(env, session.steps, session.agent.policy, session.period,
                                   config.held_out_episodes, config.seed)


def held_out_figures(scored: list[HeldOutEpisode], config: SessionConfig, metric: str) -> dict[str, Any]:
    """The summary's held-out fields from the scored episodes (`held_out_episodes`): the final
    policy's figures, and the curve with --held-out-every; {} without held-out episodes."""
    if not scored:
        return {}
    points = curve_points(scored)
    final = points[-1]
    figures: dict[str, Any] = {"held_out_episodes": config.held_out_episodes}
    if metric == "return":
        figures["held_out_return"] = final.mean_return
    else:
        figures.update(held_out_cost=final.cost, held_out_success_rate=final.success_rate)
    if config.held_out_every:
        figures["held_out_curve"] = [point.to_dict(metric) for point in points]
    return figures


def pretraining_line(demonstration_minutes: float, stats: PretrainStats) -> str:
    """One line on basic D-COACH's autoencoder pre-training."""
    how = "settled" if stats.settled else "not settled, stopped at the update limit"
    return (f"autoencoder pre-trained on the {demonstration_minutes:g}-min demonstration ({stats.images} images): "
            f"reconstruction error {stats.ae_error:.5f} after {stats.updates} updates ({how}); encoder frozen, "
            "the head learns from corrections")
