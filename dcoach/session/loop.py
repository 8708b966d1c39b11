"""The interactive loop of Algorithm 2: observe, act, get the teacher's correction, learn."""

from __future__ import annotations

import contextlib
import signal
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import gymnasium as gym
import numpy as np

from dcoach.agent import DCoachAgent
from dcoach.session.config import SessionConfig


class Teacher(Protocol):
    """Anything that corrects actions: returns h in {-1, 0, 1}^A for the agent's action."""

    def feedback(self, agent_action: np.ndarray, teacher_action: np.ndarray, step: int) -> np.ndarray: ...


def episode_seed(seed: int, episode: int) -> int:
    """The reset seed of episode number `episode` of a session seeded `seed`."""
    return int(np.random.SeedSequence([seed, episode]).generate_state(1)[0])


@dataclass
class SessionRecord:
    """What happened at every step of a session; arrays of one entry per step."""

    time: list[float] = field(default_factory=list)
    """Simulated session time at the end of the step [s]."""
    cost: list[float] = field(default_factory=list)
    """The step's cost (normalised image distance)."""
    corrected: list[bool] = field(default_factory=list)
    """Whether the teacher corrected the step's action."""
    episode: list[int] = field(default_factory=list)
    """Episode number."""
    episode_step: list[int] = field(default_factory=list)
    """Step number within its episode (1 for the first step)."""
    step_seconds: list[float] = field(default_factory=list)
    """Wall time of the step: act, env step, feedback and learning [s]."""
    episode_ends: list[tuple[int, float, float, bool]] = field(default_factory=list)
    """Per finished episode: (episode, session time at its end [s], its length [s], info['success'])."""

    def add_step(self, time: float, cost: float, corrected: bool, episode: int, episode_step: int) -> None:
        """Append one step's entries (step_seconds is appended by whoever times the step)."""
        self.time.append(time)
        self.cost.append(cost)
        self.corrected.append(corrected)
        self.episode.append(episode)
        self.episode_step.append(episode_step)

    def end_episode(self, episode: int, length: float, success: bool) -> None:
        """Note that `episode` ended after `length` [s], at the session time of the last step."""
        self.episode_ends.append((episode, self.time[-1], length, success))

    def window(self, seconds: float) -> np.ndarray:
        """Indices of the steps in the last `seconds` of simulated time."""
        times = np.asarray(self.time)
        return np.flatnonzero(times > times[-1] - seconds)


@dataclass
class SessionResult:
    record: SessionRecord
    wall_seconds: float
    """Wall time of the whole loop [s]."""
    interrupted: bool = False
    """Whether Ctrl-C stopped the session before its time was up (the record holds what was done)."""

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


ProgressCallback = Callable[[float, SessionRecord, DCoachAgent, float], None]
"""Called with (simulated time [s], record so far, agent, wall seconds so far)."""


@dataclass
class StepEvent:
    """One step of a session, as an observer (a recorder, a viewer) sees it."""

    step: int
    """Session step number, from 0."""
    time: float
    """Simulated session time at the end of the step [s]."""
    observation: np.ndarray
    """The image s_t the action was chosen on, uint8 (H, W, C)."""
    action: np.ndarray
    """a_t = pi(s_t) (A,)."""
    h: np.ndarray
    """The teacher's correction of a_t (A,) in {-1, 0, 1}."""
    label: np.ndarray | None
    """The label clip(a_t + e h_t) (A,), or None without a correction."""
    info: dict
    """The env's info after the step (cost, teacher_action, ee_px, object_px...)."""
    corrections: int
    """Corrections so far in the session."""
    agent: DCoachAgent


class StepObserver(Protocol):
    def on_step(self, event: StepEvent) -> None: ...


@contextlib.contextmanager
def stop_on_ctrl_c() -> Iterator[threading.Event]:
    """Within the block, Ctrl-C (SIGINT) sets the yielded event instead of raising, so that a loop
    can stop at the end of a step with its state whole. Elsewhere than on the main thread, a no-op."""
    requested = threading.Event()
    if threading.current_thread() is not threading.main_thread():
        yield requested
        return
    previous = signal.signal(signal.SIGINT, lambda signum, frame: requested.set())
    try:
        yield requested
    finally:
        signal.signal(signal.SIGINT, previous)


def run_session(env: gym.Env, agent: DCoachAgent, teacher: Teacher, config: SessionConfig,
                on_progress: ProgressCallback | None = None,
                observers: Sequence[StepObserver] = ()) -> SessionResult:
    """Teach `agent` on `env` with `teacher` for config.minutes of simulated time.

    Episodes are reset with seeds from `episode_seed(config.seed, n)`. `env` must report the
    oracle's action as info['teacher_action'] and the step's cost as info['cost']. Ctrl-C ends
    the session early, at the end of the step it arrived in, with `interrupted` set.
    """
    period = 1.0 / env.unwrapped.config.control_hz
    total_steps = max(1, round(config.seconds / period))
    progress_steps = max(1, round(config.progress_seconds / period))
    record = SessionRecord()
    episode, episode_step = 0, 0
    corrections = 0
    observation, info = env.reset(seed=episode_seed(config.seed, episode))
    start = time.perf_counter()
    interrupted = False
    with stop_on_ctrl_c() as stop_requested:
        for step in range(total_steps):
            step_start = time.perf_counter()
            action = agent.act(observation)
            h = teacher.feedback(action, info["teacher_action"], agent.step)
            next_observation, _, terminated, truncated, next_info = env.step(action)
            stats = agent.learn(observation, action, h)
            episode_step += 1
            record.add_step((step + 1) * period, float(next_info["cost"]), stats.corrected, episode, episode_step)
            corrections += stats.corrected
            if observers:
                event = StepEvent(step=step, time=record.time[-1], observation=observation, action=action, h=h,
                                  label=stats.label, info=next_info, corrections=corrections,
                                  agent=agent)
                for observer in observers:
                    observer.on_step(event)
            observation, info = next_observation, next_info
            if terminated or truncated:
                record.end_episode(episode, episode_step * period, bool(next_info.get("success", False)))
                episode, episode_step = episode + 1, 0
                observation, info = env.reset(seed=episode_seed(config.seed, episode))
            record.step_seconds.append(time.perf_counter() - step_start)
            if on_progress is not None and ((step + 1) % progress_steps == 0 or step + 1 == total_steps):
                on_progress(record.time[-1], record, agent, time.perf_counter() - start)
            if stop_requested.is_set():
                interrupted = True
                break
    wall_seconds = time.perf_counter() - start
    return SessionResult(record=record, wall_seconds=wall_seconds, interrupted=interrupted)


def run_fixed_policy(env: gym.Env, seed: int, seconds: float,
                     policy: Callable[[np.ndarray, dict], np.ndarray]) -> SessionRecord:
    """What a session of `seconds` would record if `policy(observation, info) -> action` acted
    alone, with no learning: the same seeded episodes as a teaching session of seed `seed`
    (the teacher's and the home pose's levels, step by step)."""
    period = 1.0 / env.unwrapped.config.control_hz
    record = SessionRecord()
    episode, episode_step = 0, 0
    observation, info = env.reset(seed=episode_seed(seed, episode))
    for step in range(max(1, round(seconds / period))):
        observation, _, terminated, truncated, info = env.step(policy(observation, info))
        episode_step += 1
        record.add_step((step + 1) * period, float(info["cost"]), False, episode, episode_step)
        if terminated or truncated:
            record.end_episode(episode, episode_step * period, bool(info.get("success", False)))
            episode, episode_step = episode + 1, 0
            observation, info = env.reset(seed=episode_seed(seed, episode))
    return record


def replay_episodes(env: gym.Env, seed: int, episodes: Sequence[int],
                    policy: Callable[[np.ndarray, dict], np.ndarray]) -> list[tuple[bool, float]]:
    """Run `policy` through whole seeded episodes of a session: (info['success'], length [s]) each."""
    period = 1.0 / env.unwrapped.config.control_hz
    outcomes = []
    for episode in episodes:
        observation, info = env.reset(seed=episode_seed(seed, episode))
        steps, done = 0, False
        while not done:
            observation, _, terminated, truncated, info = env.step(policy(observation, info))
            steps += 1
            done = terminated or truncated
        outcomes.append((bool(info.get("success", False)), steps * period))
    return outcomes


def replay_cost(env: gym.Env, seed: int, record: SessionRecord, indices: np.ndarray,
                policy: Callable[[np.ndarray, dict], np.ndarray]) -> float:
    """Mean cost of `policy(observation, info) -> action` over the same seeded episodes and steps
    as the session steps `indices`: a paired reference for the session's costs there."""
    wanted: dict[int, set[int]] = {}
    for index in indices:
        wanted.setdefault(record.episode[index], set()).add(record.episode_step[index])
    costs = []
    for episode, steps in sorted(wanted.items()):
        observation, info = env.reset(seed=episode_seed(seed, episode))
        for step in range(1, max(steps) + 1):
            observation, _, terminated, truncated, info = env.step(policy(observation, info))
            if step in steps:
                costs.append(info["cost"])
            if terminated or truncated:
                break
    return float(np.mean(costs))
