"""The interactive loop of Algorithm 2: observe, act, get the teacher's correction, learn.

`TeachingSession` holds a session between steps (and saves and restores it exactly);
`run_session` drives it for the asked teacher time, paced for a human or as fast as it can,
handling the teacher's commands, signals and periodic saves.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol, cast, runtime_checkable

import gymnasium as gym
import numpy as np

from dcoach.agent import LabelledSteps, PretrainStats
from dcoach.errors import ConfigError, SaveError
from dcoach.credit import CreditHistory, CreditWindow
from dcoach.learners import Agent, LabelLearner
from dcoach.pacing import Pacer, SelfPaced
from dcoach.session.config import SessionConfig
from dcoach.session.contract import teachable
from dcoach.session.controls import Command, Controls, LoopStatus
from dcoach.session.episodes import SessionEpisodes
from dcoach.session.held_out import PolicySnapshots
from dcoach.session.record import SessionRecord
from dcoach.stop_signals import stop_on_signals


class Teacher(Protocol):
    """Anything that corrects actions: returns h in {-1, 0, 1}^A for the agent's action; and, for
    basic D-COACH's demonstration, drives the arm itself."""

    def feedback(self, agent_action: np.ndarray, teacher_action: np.ndarray, step: int) -> np.ndarray: ...

    def demonstrate(self, previous_action: np.ndarray, teacher_action: np.ndarray) -> np.ndarray:
        """The action (A,) the teacher takes itself, given the previous action executed."""

    def intervene(self, agent_action: np.ndarray, teacher_action: np.ndarray, previous_action: np.ndarray,
                  step: int) -> np.ndarray | None:
        """hg-dagger: the teacher's own action (A,) while it is in control, else None."""

    def state_dict(self) -> dict | None:
        """What a resumed session needs to continue the teacher exactly (None: nothing, e.g. a person)."""

    def load_state_dict(self, state: dict) -> None: ...


@runtime_checkable
class AbsoluteTeacher(Protocol):
    """A teacher that gives absolute corrections: the action it wants, learnt as the label."""

    def give_action(self, agent_action: np.ndarray, teacher_action: np.ndarray, step: int) -> np.ndarray | None:
        """The action (A,) the teacher gives for the agent's action at agent step `step`, or None."""


@dataclass
class StepEvent:
    """One step of a session, as an observer (a recorder, a viewer, the corrections log) sees it."""

    step: int
    """Session step number, from 0."""
    time: float
    """Simulated session time at the end of the step [s]."""
    observation: np.ndarray
    """The image s_t the action was chosen on, uint8 (H, W, C)."""
    action: np.ndarray
    """a_t = pi(s_t) (A,)."""
    h: np.ndarray
    """The teacher's correction of a_t (A,) in {-1, 0, 1} (zero while learning is off)."""
    label: np.ndarray | None
    """The label clip(a_t + e h_t) (A,), or the teacher's own action (HG-DAgger, absolute
    corrections: h is then zero), or None without a correction."""
    agent_step: int
    """The agent's step count before it learnt from this step (the step h was given at)."""
    info: dict
    """The env's info after the step (cost, teacher_action, ee_px, object_px...)."""
    corrections: int
    """Corrections so far in the session."""
    agent: Agent
    demonstration: bool = False
    """Whether the step was part of basic D-COACH's demonstration (the teacher acted; no learning)."""
    credited: LabelledSteps | None = None
    """With credit assignment: the past steps the correction was given to, labelled (None: this
    step alone, with `label`)."""


class StepObserver(Protocol):
    def on_step(self, event: StepEvent) -> None: ...


@dataclass
class SessionResult:
    record: SessionRecord
    wall_seconds: float
    """Wall time of the session's loops, over every run of a resumed session [s]."""
    interrupted: bool = False
    """Whether the session stopped before its time was up (the record holds what was done)."""
    stopped_by: str | None = None
    """What stopped it early: 'SIGINT', 'SIGTERM', 'SIGHUP' or 'teacher' (the quit key); None if it ran out."""
    pacing: dict | None = None
    """How a real-time session kept its period in this run (`PacingReport.to_dict()`); None unpaced."""

    @property
    def steps(self) -> int:
        return len(self.record.time)

    @property
    def corrections(self) -> int:
        return int(np.sum(self.record.corrected))

    @property
    def simulated_seconds(self) -> float:
        return self.record.time[-1] if self.record.time else 0.0

    @property
    def realtime_factor(self) -> float:
        """Simulated seconds per wall second."""
        return self.simulated_seconds / self.wall_seconds if self.wall_seconds > 0 else float("inf")


ProgressCallback = Callable[[float, SessionRecord, Agent, float], None]
"""Called with (simulated time [s], record so far, agent, wall seconds so far)."""


class TeachingSession:
    """A teaching session between two steps: the env, agent and teacher, and what was done so far.

    Episodes are reset with seeds from `episode_seed(seed, n)`. `env` must report the oracle's
    action as info['teacher_action'] and the step's cost as info['cost'].

    Basic D-COACH (an agent whose config `demonstrates`): the first demonstration_minutes of the
    session's teacher time are a demonstration, in which the teacher's own actions drive the arm
    and the images are kept; right after its last step the agent pre-trains its autoencoder on
    them (`on_pretrained` is then called with the result) and learns from corrections from then on.
    The images it was pre-trained on are then `pretrained_on`, for the session folder to keep (a
    replay pre-trains a fresh agent on them).
    """

    def __init__(self, env: gym.Env, agent: Agent, teacher: Teacher, seed: int,
                 on_pretrained: Callable[[PretrainStats], None] | None = None, absolute: bool = False):
        self.env = env
        self.agent = agent
        self.teacher = teacher
        self.seed = seed
        self.world = teachable(env)
        self.period = self.world.control_period
        """Control period [s]."""
        self.episodes = SessionEpisodes(env, seed)
        """The session's seeded episodes and their record."""
        self.corrections = 0
        self.learning = True
        """False while the teacher tests the policy: corrections are then neither asked nor learnt."""
        self.wall_seconds = 0.0
        """Wall time spent in the loop by earlier runs of this session [s]."""
        self.last_h: np.ndarray | None = None
        self._episode_actions: list[np.ndarray] = []
        self.on_pretrained = on_pretrained
        self.demonstration_steps = (round(60.0 * agent.config.demonstration_minutes / self.period)
                                    if agent.config.demonstrates else 0)
        """Steps of the demonstration that opens the session (0: none)."""
        self.demonstration: list[np.ndarray] = []
        """The demonstration's images so far (emptied once the autoencoder is pre-trained on them)."""
        self.pretrained_on: np.ndarray | None = None
        """The demonstration's images (n, H, W, C) uint8 the autoencoder was pre-trained on in this
        run (None before, or in a run resumed after it: the session folder keeps them by then)."""
        config = agent.config
        if config.intervenes and not isinstance(agent, LabelLearner):
            raise ConfigError(f"{config.spec.title} learns the teacher's actions as labels: it needs the D-COACH "
                              f"network (DCoachAgent, variant {config.variant})")
        self.absolute = absolute
        """Whether the teacher gives absolute corrections (its action, the label) instead of h."""
        if absolute and not (isinstance(teacher, AbsoluteTeacher) and isinstance(agent, LabelLearner)):
            raise ConfigError("absolute corrections need a teacher that gives actions (the simulated teacher) and a "
                              f"learner that takes labels (the D-COACH network), not {type(teacher).__name__} and "
                              f"{type(agent).__name__}")
        self.credit = (CreditHistory(CreditWindow(config.credit_window, config.credit_start, self.period))
                       if config.credit_window else None)
        """With credit assignment: the current episode's recent steps a correction is credited to."""
        self.observation, self.info = self.episodes.reset()
        self._home_action = np.asarray(self.world.home_action, dtype=np.float32)
        self.snapshots = PolicySnapshots()
        """Copies of the policy at fixed points of teacher time, to be scored alone (--held-out-every)."""

    @property
    def record(self) -> SessionRecord:
        """What the session did, step by step."""
        return self.episodes.record

    @property
    def episode(self) -> int:
        """The current episode's number."""
        return self.episodes.episode

    @property
    def episode_step(self) -> int:
        """Steps taken in the current episode."""
        return self.episodes.episode_step

    @property
    def demonstrating(self) -> bool:
        """Whether the next step is a demonstration step."""
        return self.steps < self.demonstration_steps

    @property
    def steps(self) -> int:
        return len(self.record.time)

    def step(self) -> StepEvent:
        """Act on the current image, take the teacher's correction, step the env and learn (or,
        while demonstrating, let the teacher act and keep the image)."""
        if self.demonstrating:
            return self._demonstration_step()
        if self.agent.config.intervenes or self.absolute:
            return self._label_step()
        observation, info, agent = self.observation, self.info, self.agent
        action = agent.act(observation)
        h = np.asarray(self.teacher.feedback(action, info["teacher_action"], agent.step), dtype=np.int8)
        next_observation, _, terminated, truncated, next_info = self.episodes.step(action)
        agent_step = agent.step
        credited = None
        if self.credit is not None:
            self.credit.push(observation, action)
        if self.learning:
            credit = self.credit.credited() if self.credit is not None and np.any(h) else None
            stats = agent.learn(observation, action, h, credit)
            label, corrected, credited = stats.label, stats.corrected, stats.credited
        else:
            h, label, corrected = np.zeros_like(h), None, False
        if corrected:
            self.last_h = h
        self.record.mark_step(action, info.get("teacher_action"), h, intervention=False, agent_step=agent_step)
        return self._end_step(observation, action, h, label, agent_step, credited, next_observation, next_info,
                              terminated or truncated)

    def _end_step(self, observation: np.ndarray, action: np.ndarray, h: np.ndarray, label: np.ndarray | None,
                  agent_step: int, credited: LabelledSteps | None, next_observation: np.ndarray, next_info: dict,
                  done: bool) -> StepEvent:
        """Book a step the agent learnt from (corrected if it got a label) and move on to the next
        (the caller has marked its actions in the record)."""
        self._episode_actions.append(np.array(action, dtype=np.float32))
        self.episodes.mark_frozen(self.agent.encoder_frozen)
        if label is not None:
            self.episodes.mark_corrected()
            self.corrections += 1
        event = StepEvent(step=self.steps - 1, time=self.record.time[-1], observation=observation,
                          action=action, h=h, label=label, agent_step=agent_step, info=next_info,
                          corrections=self.corrections, agent=self.agent, credited=credited)
        self.observation, self.info = next_observation, next_info
        if done:
            self._next_episode()
        return event

    def _label_step(self) -> StepEvent:
        """A step whose label is the teacher's own action, clipped to the bounds. HG-DAgger: it is
        executed while the teacher is in control, the agent's otherwise. Absolute corrections: the
        agent's action is executed, the teacher's given is learnt. Steps with one count as corrected."""
        observation, info, agent = self.observation, self.info, self.agent
        proposed = agent.act(observation)
        space = self.env.action_space
        given = None
        if self.learning and agent.config.intervenes:
            previous = self._episode_actions[-1] if self._episode_actions else self._home_action
            given = self.teacher.intervene(proposed, info["teacher_action"], previous, agent.step)
        elif self.learning:
            given = cast(AbsoluteTeacher, self.teacher).give_action(proposed, info["teacher_action"], agent.step)
        label = None if given is None else np.clip(np.asarray(given, dtype=np.float32), space.low, space.high)
        action = label if label is not None and agent.config.intervenes else proposed
        next_observation, _, terminated, truncated, next_info = self.episodes.step(action)
        agent_step = agent.step
        if self.learning:
            learner = cast(LabelLearner, agent)  # checked when the session was made
            label = learner.learn_from_label(observation, label).label
        self.record.mark_step(proposed, info.get("teacher_action"), np.zeros(action.shape, dtype=np.int8),
                              intervention=given is not None and agent.config.intervenes, agent_step=agent_step)
        return self._end_step(observation, action, np.zeros(action.shape, dtype=np.int8), label, agent_step, None,
                              next_observation, next_info, terminated or truncated)

    def _demonstration_step(self) -> StepEvent:
        observation, info = self.observation, self.info
        previous = self._episode_actions[-1] if self._episode_actions else self._home_action
        space = self.env.action_space
        action = np.clip(np.asarray(self.teacher.demonstrate(previous, info["teacher_action"]), dtype=np.float32),
                         space.low, space.high)
        self.episodes.demonstrating = True
        try:
            next_observation, _, terminated, truncated, next_info = self.episodes.step(action)
        finally:
            self.episodes.demonstrating = False
        self.record.mark_step(None, info.get("teacher_action"), np.zeros(action.shape, dtype=np.int8),
                              intervention=True, agent_step=self.agent.step)
        self.demonstration.append(np.array(observation))
        self._episode_actions.append(action)
        event = StepEvent(step=self.steps - 1, time=self.record.time[-1], observation=observation, action=action,
                          h=np.zeros(action.shape, dtype=np.int8), label=None, agent_step=self.agent.step,
                          info=next_info, corrections=self.corrections, agent=self.agent, demonstration=True)
        self.observation, self.info = next_observation, next_info
        if not self.demonstrating:
            self.pretrained_on = np.stack(self.demonstration)
            stats = self.agent.pretrain_autoencoder(self.pretrained_on)
            self.demonstration = []
            if self.on_pretrained is not None:
                self.on_pretrained(stats)
        if terminated or truncated:
            self._next_episode()
        return event

    def _next_episode(self) -> None:
        self._episode_actions = []
        if self.credit is not None:
            self.credit.clear()
        self.observation, self.info = self.episodes.reset()

    def end_episode(self, success: bool) -> None:
        """End the current episode early (the teacher's reset; after at least one step) and start the next."""
        if self.episode_step == 0:
            return
        self.episodes.end_episode(success)
        self._next_episode()

    # -- saving and restoring -------------------------------------------------------------------
    def state_dict(self) -> dict:
        """Everything needed to continue exactly: agent, teacher, record, counters, and the
        actions of the current episode (replayed on restore to rebuild the world's state)."""
        return {
            "agent": self.agent.state_dict(),
            "teacher": self.teacher.state_dict(),
            "record": self.record.state_dict(),
            "episode": self.episode,
            "episode_step": self.episode_step,
            "corrections": self.corrections,
            "learning": self.learning,
            "wall_seconds": self.wall_seconds,
            "episode_actions": np.array(self._episode_actions, dtype=np.float32).reshape(
                len(self._episode_actions), self.env.action_space.shape[0]),
            "demonstration": np.array(self.demonstration).reshape(len(self.demonstration),
                                                                  *self.env.observation_space.shape),
            "snapshots": self.snapshots.state_dict(),
        }

    def load_state_dict(self, state: dict) -> None:
        """Continue a session saved by `state_dict`: the current episode is reset with its seed
        and its actions replayed, which rebuilds the simulated world exactly (the env is
        deterministic given the seed and the actions)."""
        self.agent.load_state_dict(state["agent"])
        if state["teacher"] is not None:
            self.teacher.load_state_dict(state["teacher"])
        self.episodes.record = SessionRecord.from_state(state["record"])
        self.corrections = state["corrections"]
        self.learning = state["learning"]
        self.wall_seconds = state["wall_seconds"]
        if "snapshots" in state:  # a state saved before snapshots existed has none
            self.snapshots.load_state_dict(state["snapshots"])
        actions = np.asarray(state["episode_actions"], dtype=np.float32)
        if len(actions) != state["episode_step"]:
            raise ValueError(f"saved episode has {state['episode_step']} steps but {len(actions)} actions")
        episode = state["episode"]
        if not self.world.replayable:
            # A real world cannot be rewound: the interrupted episode ends where it stopped.
            self.episodes.episode, self.episodes.episode_step = episode, len(actions)
            self.episodes.end_episode(False)
            self._episode_actions = []
            self.observation, self.info = self.episodes.start_episode(episode + 1 if len(actions) else episode)
            return
        self.observation, self.info = self.episodes.start_episode(episode)
        if self.credit is not None:
            self.credit.clear()
        for action in actions:  # the episode's steps are in the record already: replayed, not recorded
            if self.credit is not None:  # the credit history is rebuilt from the replay
                self.credit.push(self.observation, action)
            self.observation, _, _, _, self.info = self.env.step(action)
        self._episode_actions = list(actions)
        self.episodes.episode_step = len(actions)
        self.demonstration = list(np.asarray(state.get("demonstration", ())))


def _status(session: TeachingSession, total_seconds: float, paused: bool, message: str) -> LoopStatus:
    recent = session.record.cost[-max(1, round(10.0 / session.period)):]
    cost = float(np.mean(recent)) if recent else None
    return LoopStatus(time=session.steps * session.period, total=total_seconds, paused=paused,
                      learning=session.learning, corrections=session.corrections, episode=session.episode,
                      # NaN: a task without a cost (Car Racing, scored by its return) shows none.
                      cost=None if cost is None or np.isnan(cost) else cost, overruns=len(session.record.overruns),
                      h=session.last_h, message=message,
                      episode_return=float(sum(session.record.reward[-session.episode_step:]))
                      if session.episode_step and (cost is None or np.isnan(cost)) else None)


def run_session(session: TeachingSession, config: SessionConfig, on_progress: ProgressCallback | None = None,
                observers: Sequence[StepObserver] = (), controls: Controls | None = None, pace: bool = False,
                save: Callable[[TeachingSession, bool], None] | None = None,
                save_failure: Callable[[], SaveError | None] | None = None) -> SessionResult:
    """Run `session` until it holds config.minutes of teacher time (a resumed session runs the rest).

    pace: hold every step to the control period in wall time (a human teaches). An environment
    that paces itself (the real arm, `SelfPaced`) is not paced again. Either way each step that
    overran its period is kept in the record, the pacer warns on stderr while the loop falls
    behind, and the result's `pacing` says how far behind it ran. controls: the teacher's commands
    (pause, reset, learning off, save, quit). save(session, final) is called every
    config.save_seconds of wall time (final False: it may write in the background) and, with
    final True, at every exit: the end, the quit key, Ctrl-C or SIGTERM (which end the
    session at the end of the step they arrive in), and an exception (which is then re-raised).
    A save that fails raises SaveError, from `save` itself or, for one written in the background,
    from `save_failure()` (asked after every step): the session stops there, and no further save
    is tried (the folder keeps its last good one).
    """
    period = session.period
    total_steps = max(1, round(config.seconds / period))
    progress_steps = max(1, round(config.progress_seconds / period))
    start = time.perf_counter()
    wall_before = session.wall_seconds
    last_save = start
    paused, message, stopped_by = False, "", None
    world = session.env.unwrapped
    self_paced = isinstance(world, SelfPaced) and world.paces_itself
    own_pacer = Pacer(period) if pace and not self_paced else None

    def pacer() -> Pacer | None:
        return world.pacer if self_paced else own_pacer

    def save_now(final: bool = False) -> None:
        session.wall_seconds = wall_before + time.perf_counter() - start
        if save is not None:
            save(session, final)

    snapshots = session.snapshots
    snapshots.every_steps = round(60.0 * config.held_out_every / period)
    if snapshots.due(session.steps):
        snapshots.take(session.steps, session.agent.policy)
    completed = False
    with stop_on_signals() as caught:
        try:
            while session.steps < total_steps:
                for command in controls.poll() if controls is not None else ():
                    if command is Command.PAUSE:
                        paused = not paused
                    elif command is Command.RESET:
                        session.end_episode(success=False)
                    elif command is Command.LEARNING:
                        session.learning = not session.learning
                    elif command is Command.SAVE:
                        save_now()
                        last_save, message = time.perf_counter(), f"saved at {session.steps * period / 60:.1f} min"
                    elif command is Command.QUIT:
                        stopped_by = "teacher"
                if controls is not None:
                    controls.show(_status(session, config.seconds, paused, message))
                if "signal" in caught:
                    stopped_by = caught["signal"]
                if stopped_by is not None:
                    break
                if paused:
                    time.sleep(period)
                    if pacer() is not None:
                        pacer().restart()  # a pause is not lateness
                    continue
                step_start = time.perf_counter()
                overruns_before = pacer().overruns if pacer() is not None else 0
                event = session.step()
                for observer in observers:
                    observer.on_step(event)
                step_seconds = time.perf_counter() - step_start
                session.record.step_seconds.append(step_seconds)
                if snapshots.due(session.steps):  # outside the step's time: it is not the learner's cost
                    snapshots.take(session.steps, session.agent.policy)
                if save_failure is not None and (failure := save_failure()) is not None:
                    raise failure
                if on_progress is not None and (session.steps % progress_steps == 0 or session.steps == total_steps):
                    on_progress(session.record.time[-1], session.record, session.agent,
                                wall_before + time.perf_counter() - start)
                if save is not None and time.perf_counter() - last_save >= config.save_seconds:
                    save_now()
                    last_save = time.perf_counter()
                if own_pacer is not None:
                    own_pacer.wait()
                if pacer() is not None and pacer().overruns > overruns_before:
                    session.record.overruns.append((event.step, step_seconds))
            completed = True
        except SaveError:
            save = None  # writing failed: another try would only fail again or leave a half-written folder
            raise
        finally:
            if completed:
                save_now(final=True)
            elif save is not None:  # an exception is ending the session: save what was done, without hiding it
                try:
                    save_now(final=True)
                except Exception as error:
                    print(f"could not save the session: {error}", file=sys.stderr)
    return SessionResult(record=session.record, wall_seconds=session.wall_seconds,
                         interrupted=stopped_by is not None, stopped_by=stopped_by,
                         pacing=pacer().report().to_dict() if pacer() is not None else None)
