"""A session's seeded episodes, kept in its record: one wrapper for the teaching session, the
fixed-policy references and the DDPG baseline."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np

from dcoach.session.contract import teachable
from dcoach.session.record import SessionRecord, episode_seed


class SessionEpisodes(gym.Wrapper):
    """Runs `env` through the seeded episodes of a session of seed `session_seed`, recording them.

    `reset()` starts the next episode, n = 0, 1, ..., with seed episode_seed(session_seed, n) (a seed
    passed to reset is ignored: the session's decide), so every variant and reference of a session
    seed sees the same episodes. `step()` appends the step to `record` (session time, cost, episode,
    step within it) and, when the episode ends, its end (length, info['success']); the caller resets.
    """

    def __init__(self, env: gym.Env, session_seed: int, record: SessionRecord | None = None):
        super().__init__(env)
        self.session_seed = session_seed
        self.period = teachable(env).control_period
        self.record = record if record is not None else SessionRecord()
        self.episode = -1
        """The current episode's number (-1 before the first reset)."""
        self.episode_step = 0
        """Steps taken in the current episode."""
        self.demonstrating = False
        """Steps taken while set are marked as basic D-COACH's demonstration."""

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        return self.start_episode(self.episode + 1, options)

    def start_episode(self, episode: int, options: dict | None = None) -> tuple[np.ndarray, dict]:
        """Reset into episode number `episode` (a resumed session continues its own)."""
        self.episode, self.episode_step = episode, 0
        return self.env.reset(seed=episode_seed(self.session_seed, episode), options=options)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        observation, reward, terminated, truncated, info = self.env.step(action)
        self.episode_step += 1
        # A task scored by its return (Car Racing) has no cost: NaN keeps the record's columns aligned.
        self.record.add_step((len(self.record.time) + 1) * self.period, float(info.get("cost", math.nan)), False,
                             self.episode, self.episode_step, demonstration=self.demonstrating, reward=float(reward),
                             action=action)
        if terminated or truncated:
            self.end_episode(bool(info.get("success", False)))
        return observation, reward, terminated, truncated, info

    def end_episode(self, success: bool) -> None:
        """Close the current episode in the record (after at least one step; the teacher's reset key
        ends one early, without success)."""
        if self.episode_step:
            self.record.end_episode(self.episode, self.episode_step * self.period, success)

    def mark_frozen(self, frozen: bool) -> None:
        """Whether the agent's encoder was frozen once it had learnt from the last step."""
        self.record.frozen[-1] = bool(frozen)

    def mark_corrected(self) -> None:
        """The teacher corrected the last step's action (known only once the step was learnt from)."""
        self.record.corrected[-1] = True


__all__ = ["SessionEpisodes"]
