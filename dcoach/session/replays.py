"""Fixed policies run through a session's seeded episodes: the teacher's and the home pose's levels."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import NamedTuple

import gymnasium as gym
import numpy as np

from dcoach.session.contract import teachable
from dcoach.session.episodes import SessionEpisodes
from dcoach.session.record import SessionRecord, episode_seed


def run_fixed_policy(env: gym.Env, seed: int, seconds: float,
                     policy: Callable[[np.ndarray, dict], np.ndarray]) -> SessionRecord:
    """What a session of `seconds` would record if `policy(observation, info) -> action` acted
    alone, with no learning: the same seeded episodes as a teaching session of seed `seed`
    (the teacher's and the home pose's levels, step by step)."""
    episodes = SessionEpisodes(env, seed)
    observation, info = episodes.reset()
    for _ in range(max(1, round(seconds / episodes.period))):
        observation, _, terminated, truncated, info = episodes.step(policy(observation, info))
        if terminated or truncated:
            observation, info = episodes.reset()
    return episodes.record


class EpisodeOutcome(NamedTuple):
    """How a whole episode went."""

    success: bool
    """info['success'] at its end."""
    seconds: float
    """Its length [s]."""
    total_reward: float
    """Its return: the sum of its rewards."""
    steps: int
    cost: float
    """Its mean cost per step (NaN for a task without a cost)."""


def replay_episodes(env: gym.Env, seed: int, episodes: Sequence[int],
                    policy: Callable[[np.ndarray, dict], np.ndarray]) -> list[EpisodeOutcome]:
    """Run `policy` through whole seeded episodes of a session, one outcome each."""
    period = teachable(env).control_period
    outcomes = []
    for episode in episodes:
        observation, info = env.reset(seed=episode_seed(seed, episode))
        steps, done, total, cost_sum = 0, False, 0.0, 0.0
        while not done:
            observation, reward, terminated, truncated, info = env.step(policy(observation, info))
            steps, total = steps + 1, total + float(reward)
            cost_sum += float(info.get("cost", np.nan))
            done = terminated or truncated
        outcomes.append(EpisodeOutcome(bool(info.get("success", False)), steps * period, total, steps,
                                       cost_sum / steps))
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
