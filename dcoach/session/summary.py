"""The figures of a session, as summary.json holds them: one typed record for teaching sessions and
for the baselines (DDPG, the teacher's and the home pose's references), and the references they
are measured against."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from dcoach.learners import Agent
from dcoach.session.config import SessionConfig
from dcoach.session.contract import teachable
from dcoach.session.loop import SessionResult
from dcoach.session.record import SessionRecord
from dcoach.session.replays import replay_cost, replay_episodes


@dataclass(frozen=True)
class SuccessFigures:
    """For tasks whose episodes end in success, over the episodes that ended in the last
    `SessionConfig.success_seconds` (the teacher's on the same seeded episodes)."""

    episodes_scored: int
    success_rate: float | None
    teacher_success_rate: float | None
    """None on a real arm, whose world cannot replay the session's episodes."""
    mean_success_seconds: float | None
    """Mean length of the successful episodes [s] (None where none succeeded)."""
    teacher_mean_success_seconds: float | None


@dataclass(frozen=True)
class ReturnFigures:
    """For a task scored by its return (Car Racing), over the episodes that ended in the last
    `SessionConfig.success_seconds` of the session (the last episode that ended, if none did
    then): the policy's mean return, and the teacher's and the home action's on the same seeded
    episodes."""

    return_episodes: int
    """Episodes the final return is the mean of (0: none has ended yet)."""
    final_return: float | None
    teacher_return: float | None
    """The teacher driving the same episodes itself (None while running)."""
    home_return: float | None
    """The home action (the car standing still) held through them (None while running)."""


@dataclass(frozen=True)
class SessionSummary:
    """What summary.json holds. Fields a kind of session has not are None (a baseline has no
    agent); `success` and `device` are written only for the tasks and backends that have them."""

    task: str
    variant: str
    seed: int
    minutes: float
    """Teacher time asked for [simulated min]."""
    steps: int
    corrections: int
    final_cost: float | None
    """Mean cost over the last SessionConfig.final_seconds (None before the first step)."""
    teacher_cost: float | None
    """The teacher's mean cost over the same seeded episodes and steps (None while running, and on a real arm)."""
    home_cost: float | None
    """The home pose held over the same steps (None likewise)."""
    wall_s: float
    realtime_factor: float
    """Simulated seconds per wall second."""
    obs: str | None = None
    """'image' or 'state' (None for the baselines)."""
    hz: float | None = None
    demonstration_minutes: float = 0.0
    """Teacher time of basic D-COACH's demonstration [min]."""
    pretraining: dict | None = None
    step_ms_p50: float | None = None
    step_ms_p99: float | None = None
    overruns: int = 0
    """Steps that overran their control period (real-time sessions)."""
    overrun_ms_max: float | None = None
    pacing: dict | None = None
    """How a real-time session kept its period (`dcoach.pacing.PacingReport`)."""
    ae_error: float | None = None
    encoder_frozen: bool | None = None
    interrupted: bool = False
    stopped_by: str | None = None
    """'SIGINT', 'SIGTERM', 'SIGHUP' or 'teacher' (the quit key) if it stopped early."""
    agent_config: dict | None = None
    preset: str | None = None
    """The preset the session's settings started from ('tuned' or 'paper'; None for the baselines)."""
    settings: dict | None = None
    """Every setting the session was made with: agent, teacher, env, task, coach."""
    first_frozen_minutes: float | None = None
    """When the encoder was first frozen [simulated min] (None: never, or no encoder)."""
    frozen_fraction: float | None = None
    """Fraction of the session's steps that ended with the encoder frozen."""
    held_out_episodes: int = 0
    """Held-out episodes the final policy ran alone at the end, no teacher (--held-out-episodes)."""
    held_out_cost: float | None = None
    """Its mean cost over them (the policy's own level; hg-dagger's final_cost has steps the teacher drove)."""
    held_out_return: float | None = None
    """A task scored by its return: the mean return over them."""
    held_out_success_rate: float | None = None
    held_out_curve: list[dict] | None = None
    """The policy alone at fixed points of teacher time (--held-out-every): {"minute", "episodes",
    "cost", "return", "success_rate"} a point (the task's figure; the other None), minute 0 first,
    the final policy last (None: not scored so; `dcoach.session.held_out.HeldOutPoint`)."""
    freezes: int | None = None
    unfreezes: int | None = None
    """Times the encoder went from frozen back to training."""
    success: SuccessFigures | None = None
    device: dict | None = None
    """The real arm's bus, camera and I/O figures."""
    session_dir: str | None = None
    """Where an evaluation's session wrote its files."""
    metric: str = "cost"
    """The task's figure: 'cost' (final_cost, teacher_cost, home_cost) or 'return' (`returns`)."""
    returns: ReturnFigures | None = None
    """A task scored by its return: its figures (the cost fields are then None)."""

    def to_dict(self) -> dict[str, Any]:
        """summary.json's object: the success and return figures flattened in, `success`,
        `device` and `session_dir` only where there are some. A task scored by its return has
        "metric": "return" and no cost fields; a cost task's object has no metric (it is 'cost')."""
        values = {field.name: getattr(self, field.name) for field in dataclasses.fields(self)}
        success, device, session_dir = values.pop("success"), values.pop("device"), values.pop("session_dir")
        metric, returns = values.pop("metric"), values.pop("returns")
        if values["held_out_curve"] is None:  # a session not scored over time writes what it always did
            del values["held_out_curve"]
        if metric == "return":
            for name in ("final_cost", "teacher_cost", "home_cost"):
                del values[name]
            values["metric"] = metric
            values.update(dataclasses.asdict(returns) if returns is not None else
                          {field.name: None for field in dataclasses.fields(ReturnFigures)})
        if success is not None:
            values.update(dataclasses.asdict(success))
        if device is not None:
            values["device"] = device
        if session_dir is not None:
            values["session_dir"] = session_dir
        return values

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> "SessionSummary":
        """A summary read back from summary.json."""
        names = {field.name for field in dataclasses.fields(SuccessFigures)}
        success = SuccessFigures(**{name: values[name] for name in names}) if "success_rate" in values else None
        return_names = {field.name for field in dataclasses.fields(ReturnFigures)}
        returns = (ReturnFigures(**{name: values.get(name) for name in return_names})
                   if values.get("metric") == "return" else None)
        known = {field.name for field in dataclasses.fields(cls)} - {"returns"}
        costs = {name: values.get(name) for name in ("final_cost", "teacher_cost", "home_cost")}
        return cls(**{**costs, **{key: value for key, value in values.items() if key in known}}, success=success,
                   returns=returns)

    def replace(self, **changes: Any) -> "SessionSummary":
        return dataclasses.replace(self, **changes)


def summarise(task_name: str, agent: Agent, session: SessionConfig, period: float, result: SessionResult,
              teacher_cost: float | None, home_cost: float | None, preset: str | None = None,
              settings: dict | None = None, metric: str = "cost",
              returns: ReturnFigures | None = None) -> SessionSummary:
    """The figures of a teaching session (the references are None in the summaries a session keeps
    current while it runs; they are measured when it ends). preset, settings: what the session was
    made with (`dcoach.session.settings.SessionSettings`). metric 'return': the cost fields are None and
    `returns` (`return_figures`) holds the figures."""
    window = result.record.window(session.final_seconds)
    freezing = result.record.freezing(period) if agent.has_autoencoder else None
    step_ms = 1e3 * np.asarray(result.record.step_seconds)
    overrun_ms = [1e3 * seconds for _, seconds in result.record.overruns]
    return SessionSummary(
        task=task_name, variant=agent.config.variant, seed=session.seed, minutes=session.minutes,
        steps=result.steps, corrections=result.corrections,
        final_cost=float(np.mean(np.asarray(result.record.cost)[window])) if result.steps and metric == "cost" else None,
        teacher_cost=teacher_cost, home_cost=home_cost, wall_s=result.wall_seconds,
        realtime_factor=result.realtime_factor,
        obs="state" if len(agent.obs_shape) == 1 else "image", hz=1.0 / period,
        demonstration_minutes=result.record.demonstration_seconds / 60.0,
        pretraining=agent.pretrained.to_dict() if agent.pretrained is not None else None,
        step_ms_p50=float(np.percentile(step_ms, 50)) if len(step_ms) else None,
        step_ms_p99=float(np.percentile(step_ms, 99)) if len(step_ms) else None,
        overruns=len(overrun_ms), overrun_ms_max=max(overrun_ms, default=None), pacing=result.pacing,
        ae_error=None if np.isnan(agent.ae_error) else agent.ae_error, encoder_frozen=agent.encoder_frozen,
        interrupted=result.interrupted, stopped_by=result.stopped_by, agent_config=agent.config.to_dict(),
        preset=preset, settings=settings, metric=metric, returns=returns,
        **(dataclasses.asdict(freezing) if freezing is not None else {}))


def return_figures(env: gym.Env, session: SessionConfig, record: SessionRecord,
                   references: bool = True) -> ReturnFigures:
    """The return figures of a session (`ReturnFigures`); with `references` (and a world that
    can replay the session's episodes) the teacher's and the home action's on the same episodes."""
    scored = record.scored_returns(session.success_seconds) if record.time else []
    final = float(np.mean([total for _, _, total in scored])) if scored else None
    teacher = home = None
    if references and scored and teachable(env).replayable:
        episodes = [episode for episode, _, _ in scored]
        home_action = teachable(env).home_action

        def mean_return(policy) -> float:
            return float(np.mean([outcome.total_reward for outcome in replay_episodes(env, session.seed, episodes,
                                                                                      policy)]))
        teacher = mean_return(lambda obs, info: info["teacher_action"])
        home = mean_return(lambda obs, info: home_action)
    return ReturnFigures(return_episodes=len(scored), final_return=final, teacher_return=teacher, home_return=home)


def success_figures(env: gym.Env, session: SessionConfig, record: SessionRecord) -> SuccessFigures:
    """The policy's success over the episodes that ended in the last session.success_seconds, and
    the teacher's on the same seeded episodes."""
    last = record.time[-1] - session.success_seconds
    ended = [end for end in record.episode_ends if end[1] > last] or record.episode_ends[-1:]
    # A real world cannot replay the session's episodes for the teacher's reference.
    teacher = [(outcome.success, outcome.seconds) for outcome in replay_episodes(
        env, session.seed, [end[0] for end in ended], lambda obs, info: info["teacher_action"])
    ] if teachable(env).replayable else []

    def mean_time(outcomes: list[tuple[bool, float]]) -> float | None:
        times = [seconds for success, seconds in outcomes if success]
        return float(np.mean(times)) if times else None

    policy = [(end[3], end[2]) for end in ended]
    return SuccessFigures(
        episodes_scored=len(ended),
        success_rate=float(np.mean([s for s, _ in policy])) if policy else None,
        teacher_success_rate=float(np.mean([s for s, _ in teacher])) if teacher else None,
        mean_success_seconds=mean_time(policy), teacher_mean_success_seconds=mean_time(teacher))


def reference_costs(env: gym.Env, seed: int, record: SessionRecord,
                    window: np.ndarray) -> tuple[float | None, float | None]:
    """(teacher, home): the mean cost of the teacher acting itself and of the home pose held, over
    the same seeded episodes and steps as the session steps `window`; (None, None) on a real arm,
    whose world cannot replay them."""
    world = teachable(env)
    if not world.replayable:
        return None, None
    home = world.home_action
    teacher_cost = replay_cost(env, seed, record, window, lambda obs, info: info["teacher_action"])
    home_cost = replay_cost(env, seed, record, window, lambda obs, info: home)
    return teacher_cost, home_cost


def baseline_summary(task_name: str, variant: str, env: gym.Env, session: SessionConfig, record: SessionRecord,
                     wall_seconds: float, metric: str = "cost") -> SessionSummary:
    """The summary of a session not taught by D-COACH (DDPG, or a fixed policy), with the figures a
    teaching session has (of `metric`)."""
    window = record.window(session.final_seconds)
    world = teachable(env)
    costs: dict[str, float | None] = dict(final_cost=None, teacher_cost=None, home_cost=None)
    returns = None
    if metric == "return":
        returns = return_figures(env, session, record)
    else:
        teacher_cost, home_cost = reference_costs(env, session.seed, record, window)
        costs = dict(final_cost=float(np.mean(np.asarray(record.cost)[window])), teacher_cost=teacher_cost,
                     home_cost=home_cost)
    return SessionSummary(
        task=task_name, variant=variant, seed=session.seed, minutes=session.minutes, steps=len(record.time),
        corrections=0, **costs, wall_s=wall_seconds, realtime_factor=record.time[-1] / wall_seconds,
        hz=1.0 / world.control_period, metric=metric, returns=returns,
        success=success_figures(env, session, record) if world.episodic_success else None)


__all__ = ["ReturnFigures", "SessionSummary", "SuccessFigures", "return_figures", "baseline_summary", "reference_costs", "success_figures", "summarise"]
