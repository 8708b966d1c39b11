"""The policy alone over time: copies of the policy kept at fixed points of teacher time, scored
after the session on held-out episodes, with no teacher, no learning and outside teacher time.

Scoring happens once the session's loop has ended (a person teaching is not kept waiting), from
snapshots that the session's state keeps, so a resumed session's curve is the uninterrupted one's.
"""

from __future__ import annotations

import copy
import csv
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import gymnasium as gym
import numpy as np

from dcoach.checkpoint import Policy, policy_from_payload, policy_payload
from dcoach.session.contract import teachable
from dcoach.session.replays import replay_episodes

HELD_OUT_SEED = 1_000_000
"""Held-out episodes use seeds from here on, which no teaching session of a seed below it uses."""
HELD_OUT_FILE = "held_out.csv"
"""The curve of the policy alone, one row per scored episode, in a session's output folders."""
T = TypeVar("T")  # what a curve keeps a copy of at each step: a policy, or an actor's weights
SNAPSHOT_TASK = "held-out snapshot"
"""The task name a snapshot's payload carries (a snapshot never leaves its session's state)."""


@dataclass(frozen=True)
class HeldOutEpisode:
    """One held-out episode of a policy alone."""

    minute: float
    """Teacher time at which the policy was taken [simulated min]."""
    episode: int
    """Its number among the held-out episodes (seed `episode_seed(HELD_OUT_SEED + seed, episode)`)."""
    steps: int
    cost: float | None
    """Mean cost per step (None for a task scored by its return)."""
    total_reward: float
    """Its return: the sum of its rewards."""
    success: bool | None
    """info['success'] at its end (None for a task without success)."""


def run_held_out(env: gym.Env, act: Callable[[np.ndarray], np.ndarray], episodes: int, seed: int,
                 minute: float = 0.0) -> list[HeldOutEpisode]:
    """A policy `act(observation) -> action` alone over `episodes` held-out episodes of session
    seed `seed`, one record each (the env reset with each episode's seed, so the same episodes
    for every policy of the session)."""
    episodic = teachable(env).episodic_success
    outcomes = replay_episodes(env, HELD_OUT_SEED + seed, range(episodes), lambda observation, info: act(observation))
    return [HeldOutEpisode(minute, episode, outcome.steps, None if np.isnan(outcome.cost) else outcome.cost,
                           outcome.total_reward, outcome.success if episodic else None)
            for episode, outcome in enumerate(outcomes)]


@dataclass(frozen=True)
class HeldOutPoint:
    """A policy's figures over its held-out episodes: one point of the curve."""

    minute: float
    episodes: int
    cost: float | None
    """Mean cost per step over every step of the episodes (None for a task scored by its return)."""
    mean_return: float
    success_rate: float | None

    @classmethod
    def of(cls, scored: Sequence[HeldOutEpisode]) -> "HeldOutPoint":
        steps = sum(episode.steps for episode in scored)
        costs = [episode.cost for episode in scored]
        successes = [episode.success for episode in scored]
        return cls(minute=scored[0].minute, episodes=len(scored),
                   cost=None if None in costs else sum(c * e.steps for c, e in zip(costs, scored)) / steps,
                   mean_return=float(np.mean([episode.total_reward for episode in scored])),
                   success_rate=None if None in successes else float(np.mean(successes)))

    def to_dict(self, metric: str) -> dict[str, Any]:
        """summary.json's entry: the task's figure ('cost' or 'return'), the other None."""
        return {"minute": self.minute, "episodes": self.episodes,
                "cost": self.cost if metric == "cost" else None,
                "return": self.mean_return if metric == "return" else None,
                "success_rate": self.success_rate}


def held_out_performance(env: gym.Env, act: Callable[[np.ndarray], np.ndarray], episodes: int,
                         seed: int = 0) -> tuple[float, float | None]:
    """A policy `act(observation) -> action` alone, with no learning, over `episodes` held-out
    episodes: (mean cost over every step, success rate or None for a task without success)."""
    point = HeldOutPoint.of(run_held_out(env, act, episodes, seed))
    return float(point.cost), point.success_rate


def held_out_returns(env: gym.Env, act: Callable[[np.ndarray], np.ndarray], episodes: int, seed: int = 0) -> float:
    """A policy `act(observation) -> action` alone over `episodes` held-out episodes (the seeds of
    `held_out_performance`): its mean return, for a task scored by its return."""
    return HeldOutPoint.of(run_held_out(env, act, episodes, seed)).mean_return


def curve_points(scored: Sequence[HeldOutEpisode]) -> list[HeldOutPoint]:
    """The curve's points, by minute, from its episodes."""
    minutes = sorted({episode.minute for episode in scored})
    return [HeldOutPoint.of([episode for episode in scored if episode.minute == minute]) for minute in minutes]


def write_held_out(out: Path, scored: Sequence[HeldOutEpisode], metric: str) -> None:
    """OUT/held_out.csv: minute, episode, steps, cost, return, success (empty where a task has none)."""
    with open(out / HELD_OUT_FILE, "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(["minute", "episode", "steps", "cost", "return", "success"])
        for row in scored:
            writer.writerow([f"{row.minute:g}", row.episode, row.steps,
                             "" if row.cost is None or metric != "cost" else repr(row.cost), repr(row.total_reward),
                             "" if row.success is None else int(row.success)])


class PolicySnapshots:
    """Copies of a session's policy every `every_steps` steps of teacher time, from step 0 (none
    when `every_steps` is 0), kept until the session ends and saved with its state."""

    def __init__(self, every_steps: int = 0):
        self.every_steps = every_steps
        self.kept: dict[int, Policy] = {}
        """The policies by the session step they were taken at."""

    def due(self, steps: int) -> bool:
        """Whether a copy is to be taken after `steps` steps."""
        return self.every_steps > 0 and steps % self.every_steps == 0 and steps not in self.kept

    def take(self, steps: int, policy: Policy) -> None:
        self.kept[steps] = copy.deepcopy(policy)

    def state_dict(self) -> dict[str, Any]:
        return {"every_steps": self.every_steps, "steps": sorted(self.kept),
                "policies": [policy_payload(self.kept[step], SNAPSHOT_TASK) for step in sorted(self.kept)]}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.kept = {int(step): policy_from_payload(payload, "a held-out snapshot of the saved session")[0]
                     for step, payload in zip(state["steps"], state["policies"])}

    def curve(self, env: gym.Env, final_steps: int, final: Policy, period: float, episodes: int,
              seed: int) -> list[HeldOutEpisode]:
        """Every snapshot, and the final policy (at `final_steps`, in place of a snapshot taken
        there), over `episodes` held-out episodes each, in a world that can run them unattended
        (simulation); [] otherwise. period: control period [s]."""
        if not teachable(env).replayable:
            return []
        return scored_over_time(env, ((step, policy.act) for step, policy in in_step_order(self.kept, final_steps, final)),
                                period, episodes, seed)


def in_step_order(kept: Mapping[int, T], final_steps: int, final: T) -> list[tuple[int, T]]:
    """The copies `kept` by step from before `final_steps`, then `final` at `final_steps` (in place
    of a copy taken there), in the order of their steps."""
    return sorted({**{step: held for step, held in kept.items() if step < final_steps}, final_steps: final}.items(),
                  key=lambda item: item[0])


def scored_over_time(env: gym.Env, acts: Iterable[tuple[int, Callable[[np.ndarray], np.ndarray]]], period: float,
                     episodes: int, seed: int) -> list[HeldOutEpisode]:
    """Each (step, act) policy alone over `episodes` held-out episodes (`run_held_out`), at the
    minute of teacher time its step is (period: control period [s]). `acts` is taken one at a
    time, after the episodes of the one before: a caller may load each policy as it is reached."""
    return [episode for step, act in acts
            for episode in run_held_out(env, act, episodes, seed, minute=round(step * period / 60.0, 6))]


__all__ = ["HELD_OUT_FILE", "HELD_OUT_SEED", "HeldOutEpisode", "HeldOutPoint", "PolicySnapshots", "curve_points", "in_step_order", "scored_over_time", "held_out_performance", "held_out_returns",
           "run_held_out", "write_held_out"]
