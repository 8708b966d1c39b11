"""The DDPG baseline: stable-baselines3's DDPG with its CNN policy on the same environment,
rewarded with the negative cost, for the same simulated time as a teaching session.

Used by `python -m tasks.evaluate --variants ... ddpg`; it writes the same summary.json and
costs.csv as a teaching session, so that the evaluation treats both alike.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dcoach.session import SessionConfig
from dcoach.session.episodes import SessionEpisodes
from dcoach.session.summary import SessionSummary, baseline_summary
from dcoach.registry import task_spec
from tasks.session_end import write_baseline


@dataclass(frozen=True)
class DDPGConfig:
    """DDPG's settings; stable-baselines3's defaults except where images make them unworkable."""

    buffer_size: int = 20_000
    """Replay buffer [transitions]: the default 1e6 of 64x64x3 images would take 12 GB."""
    batch_size: int = 64
    """Minibatch per gradient step."""
    learning_starts: int = 200
    """Random steps before learning."""
    action_noise: float = 0.1
    """Standard deviation of the Gaussian exploration noise, in action units."""
    updates_per_second: float = 10.0
    """Gradient steps per simulated second: stable-baselines3's one per step at the arm's 10 Hz.
    At Car Racing's 50 Hz one a step would give the car five times the arm's updates per second
    of teacher time, at x0.2 real time (100 ms a step on one core); this keeps the arm's rate."""

    def train_every(self, period: float) -> int:
        """Environment steps per gradient step for a control period [s] (at least 1)."""
        return max(1, round(1.0 / (self.updates_per_second * period)))


def run_ddpg(task: str, make_env, seed: int, minutes: float, out: Path,
             config: DDPGConfig = DDPGConfig()) -> SessionSummary:
    """Train DDPG for `minutes` of simulated time; write and return a session-like summary."""
    import torch
    from stable_baselines3 import DDPG
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.noise import NormalActionNoise

    torch.set_num_threads(1)
    base = make_env()
    env = SessionEpisodes(base, seed)  # the session's seeded episodes, recorded as DDPG steps them
    steps = max(1, round(60.0 * minutes / env.period))
    actions = base.action_space.shape[0]

    model = DDPG("CnnPolicy", env, buffer_size=config.buffer_size, batch_size=config.batch_size,
                 learning_starts=config.learning_starts, optimize_memory_usage=True,
                 train_freq=(config.train_every(env.period), "step"),
                 replay_buffer_kwargs={"handle_timeout_termination": False},
                 action_noise=NormalActionNoise(np.zeros(actions), config.action_noise * np.ones(actions)),
                 seed=seed, device="cpu", verbose=0)
    # Without a logger of its own, SB3 makes a folder /tmp/SB3-<date> per run and leaves it there.
    model.set_logger(Logger(folder=None, output_formats=[]))
    start = time.perf_counter()
    model.learn(total_timesteps=steps)
    wall = time.perf_counter() - start

    summary = baseline_summary(task, "ddpg", base, SessionConfig(minutes=minutes, seed=seed), env.record, wall,
                               metric=task_spec(task).metric)
    write_baseline(out, summary, env.record)
    base.close()
    return summary
