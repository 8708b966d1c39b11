"""What a session did, step by step, and the seeds of its episodes."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np


def episode_seed(seed: int, episode: int) -> int:
    """The reset seed of episode number `episode` of a session seeded `seed`."""
    return int(np.random.SeedSequence([seed, episode]).generate_state(1)[0])


@dataclass(frozen=True)
class FreezingFigures:
    """When and how much a session's encoder was frozen (variant A; basic after its pre-training)."""

    first_frozen_minutes: float | None
    """Session time at the end of the first frozen step [min] (None: never frozen)."""
    frozen_fraction: float
    """Fraction of the session's steps that ended with the encoder frozen."""
    freezes: int
    """Times the encoder went from training to frozen."""
    unfreezes: int
    """Times it went from frozen back to training."""


@dataclass
class SessionRecord:
    """What happened at every step of a session; arrays of one entry per step."""

    time: list[float] = field(default_factory=list)
    """Simulated session time at the end of the step [s]."""
    cost: list[float] = field(default_factory=list)
    """The step's cost (normalised image distance; NaN for a task without a cost, Car Racing)."""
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
    overruns: list[tuple[int, float]] = field(default_factory=list)
    """Paced sessions: (step, its wall time [s]) of every step that overran its control period."""
    demonstration: list[bool] = field(default_factory=list)
    """Whether the step was part of basic D-COACH's demonstration (the teacher acting itself)."""
    frozen: list[bool] = field(default_factory=list)
    """Whether the agent's encoder was frozen once it had learnt from the step."""
    reward: list[float] = field(default_factory=list)
    """The environment's reward for the step (episode returns are its sums)."""
    action: list[list[float]] = field(default_factory=list)
    """The action executed (A,): the policy's, or the teacher's while it drove (takeover, demonstration)."""
    policy_action: list[list[float]] = field(default_factory=list)
    """The policy's own action pi(s_t) (A,); NaN where it did not act (a demonstration step)."""
    teacher_action: list[list[float]] = field(default_factory=list)
    """The simulated teacher's (oracle's) action for s_t (A,), info['teacher_action']; NaN where the env has none."""
    h: list[list[int]] = field(default_factory=list)
    """The correction h_t (A,) in {-1, 0, 1} (0 where none, and on takeover and demonstration steps)."""
    intervention: list[bool] = field(default_factory=list)
    """Whether the teacher's own action was executed (an HG-DAgger takeover, a demonstration step)."""
    agent_step: list[int] = field(default_factory=list)
    """The agent's step count before it learnt from the step (the step a label was given at)."""

    def add_step(self, time: float, cost: float, corrected: bool, episode: int, episode_step: int,
                 demonstration: bool = False, reward: float = math.nan, action: np.ndarray | None = None) -> None:
        """Append one step's entries (step_seconds is appended by whoever times the step; the
        teaching loop fills in the policy's and teacher's actions, h and the agent step with `mark_step`)."""
        executed = [] if action is None else [float(value) for value in np.asarray(action).ravel()]
        self.action.append(executed)
        self.policy_action.append([math.nan] * len(executed))
        self.teacher_action.append([math.nan] * len(executed))
        self.h.append([0] * len(executed))
        self.intervention.append(False)
        self.agent_step.append(-1)
        self.reward.append(reward)
        self.demonstration.append(demonstration)
        self.frozen.append(False)
        self.time.append(time)
        self.cost.append(cost)
        self.corrected.append(corrected)
        self.episode.append(episode)
        self.episode_step.append(episode_step)

    def mark_step(self, policy_action: np.ndarray | None, teacher_action: np.ndarray | None, h: np.ndarray,
                  intervention: bool, agent_step: int) -> None:
        """What the teaching loop knows of the last step beyond the executed action: the policy's
        own action (None: it did not act), the oracle's (None: the env gives none), h, whether the
        teacher's action was executed, and the agent step it was learnt at."""
        size = len(self.action[-1])
        self.policy_action[-1] = ([math.nan] * size if policy_action is None
                                  else [float(value) for value in np.asarray(policy_action).ravel()])
        self.teacher_action[-1] = ([math.nan] * size if teacher_action is None
                                   else [float(value) for value in np.asarray(teacher_action).ravel()])
        self.h[-1] = [int(value) for value in np.asarray(h).ravel()]
        self.intervention[-1] = bool(intervention)
        self.agent_step[-1] = int(agent_step)

    @property
    def has_step_actions(self) -> bool:
        """Whether every step's actions, h and agent step were kept (sessions saved before they
        were have none)."""
        return len(self.action) == len(self.time) and all(step >= 0 for step in self.agent_step)

    def end_episode(self, episode: int, length: float, success: bool) -> None:
        """Note that `episode` ended after `length` [s], at the session time of the last step."""
        self.episode_ends.append((episode, self.time[-1], length, success))

    def window(self, seconds: float) -> np.ndarray:
        """Indices of the steps in the last `seconds` of simulated time."""
        times = np.asarray(self.time)
        if times.size == 0:
            return np.zeros(0, dtype=np.int64)
        return np.flatnonzero(times > times[-1] - seconds)

    def state_dict(self) -> dict:
        """The record as plain lists, for session saves."""
        return asdict(self)

    @classmethod
    def from_state(cls, state: dict) -> "SessionRecord":
        record = cls(**{name: list(values) for name, values in state.items()})
        record.episode_ends = [tuple(end) for end in record.episode_ends]
        record.overruns = [tuple(overrun) for overrun in record.overruns]
        if len(record.demonstration) != len(record.time):  # saved before demonstrations existed
            record.demonstration = [False] * len(record.time)
        if len(record.frozen) != len(record.time):  # saved before the frozen column existed
            record.frozen = [False] * len(record.time)
        if len(record.reward) != len(record.time):  # saved before rewards were recorded
            record.reward = [math.nan] * len(record.time)
        if len(record.action) != len(record.time):  # saved before each step's actions were kept: none
            for name in ("action", "policy_action", "teacher_action", "h", "intervention", "agent_step"):
                setattr(record, name, [])
        return record

    def episode_returns(self) -> list[tuple[int, float, float]]:
        """Per episode that ended, in order: (episode, session time at its end [s], its return: the
        sum of its rewards). Episodes with demonstration steps (basic D-COACH's opening, driven by
        the teacher) are left out."""
        totals: dict[int, float] = {}
        demonstrated: set[int] = set()
        for episode, reward, demonstration in zip(self.episode, self.reward, self.demonstration):
            totals[episode] = totals.get(episode, 0.0) + reward
            if demonstration:
                demonstrated.add(episode)
        return [(episode, end_time, totals[episode]) for episode, end_time, _, _ in self.episode_ends
                if episode not in demonstrated and episode in totals]

    def scored_returns(self, seconds: float) -> list[tuple[int, float, float]]:
        """`episode_returns` of the episodes that ended in the last `seconds` of session time, or
        the last one that ended if none did then (none if no episode has ended)."""
        returns = self.episode_returns()
        if not returns:
            return []
        last = self.time[-1] - seconds
        return [entry for entry in returns if entry[1] > last] or returns[-1:]

    def freezing(self, period: float) -> "FreezingFigures":
        """How long and how often the encoder was frozen, for steps of `period` [s]."""
        frozen = np.asarray(self.frozen, dtype=bool)
        if frozen.size == 0:
            return FreezingFigures(first_frozen_minutes=None, frozen_fraction=0.0, freezes=0, unfreezes=0)
        changes = np.diff(frozen.astype(np.int8))
        first = int(np.argmax(frozen)) if frozen.any() else None
        return FreezingFigures(
            first_frozen_minutes=None if first is None else (first + 1) * period / 60.0,
            frozen_fraction=float(frozen.mean()), freezes=int(np.sum(changes == 1) + frozen[0]),
            unfreezes=int(np.sum(changes == -1)))

    @property
    def demonstration_seconds(self) -> float:
        """Teacher time spent demonstrating [s] (basic D-COACH; 0 otherwise)."""
        steps = int(np.sum(self.demonstration))
        return self.time[steps - 1] if steps else 0.0
