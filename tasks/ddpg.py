"""The DDPG baseline: stable-baselines3's DDPG with its CNN policy on the same environment,
rewarded with the negative cost, for the same simulated time as a teaching session.

Used by `python -m tasks.evaluate --variants ... ddpg`; it writes the same summary.json and
costs.csv as a teaching session, so that the evaluation treats both alike, and with held-out
episodes the same held_out.csv: its actor alone (no exploration noise) at fixed points of its
simulated time, scored after its training.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dcoach.session import SessionConfig
from dcoach.session.episodes import SessionEpisodes
from dcoach.session.held_out import HeldOutEpisode, in_step_order, scored_over_time, write_held_out
from dcoach.session.summary import SessionSummary, baseline_summary
from dcoach.registry import task_spec
from tasks.session_end import held_out_figures, write_baseline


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


def actor_snapshots(every_steps: int):
    """A stable-baselines3 callback keeping a copy of the actor's weights every `every_steps`
    environment steps, from step 0 (`.kept`: step -> state dict; none when `every_steps` is 0)."""
    from stable_baselines3.common.callbacks import BaseCallback

    class ActorSnapshots(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.kept: dict[int, dict[str, Any]] = {}

        def keep(self) -> None:
            if every_steps and self.num_timesteps % every_steps == 0 and self.num_timesteps not in self.kept:
                self.kept[self.num_timesteps] = copy.deepcopy(self.model.actor.state_dict())

        def _on_training_start(self) -> None:
            self.keep()

        def _on_step(self) -> bool:
            self.keep()
            return True

    return ActorSnapshots()


def held_out_curve(model, env, kept: dict[int, dict[str, Any]], final_steps: int, period: float, episodes: int,
                   seed: int) -> list[HeldOutEpisode]:
    """Each kept actor and the final one (at `final_steps`) alone, deterministic (no exploration
    noise), over the session's `episodes` held-out episodes (`scored_over_time`), each loaded into
    the model as it is reached. period: control period [s]."""
    final = copy.deepcopy(model.actor.state_dict())

    def actors():
        for step, weights in in_step_order(kept, final_steps, final):
            model.actor.load_state_dict(weights)
            yield step, lambda observation: model.predict(observation, deterministic=True)[0]
    try:
        return scored_over_time(env, actors(), period, episodes, seed)
    finally:
        model.actor.load_state_dict(final)


def run_ddpg(task: str, make_env, seed: int, minutes: float, out: Path,
             config: DDPGConfig = DDPGConfig(), held_out_episodes: int = 0,
             held_out_every: float = 0.0) -> SessionSummary:
    """Train DDPG for `minutes` of simulated time; write and return a session-like summary. With
    `held_out_episodes`, its actor alone is scored on that many held-out episodes at the end, and
    with `held_out_every` [simulated min] at each such point of its training too (held_out.csv)."""
    import torch
    from stable_baselines3 import DDPG
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.noise import NormalActionNoise

    torch.set_num_threads(1)
    session = SessionConfig(minutes=minutes, seed=seed, held_out_episodes=held_out_episodes,
                            held_out_every=held_out_every)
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
    snapshots = actor_snapshots(round(60.0 * held_out_every / env.period) if held_out_episodes else 0)
    start = time.perf_counter()
    model.learn(total_timesteps=steps, callback=snapshots)
    wall = time.perf_counter() - start

    metric = task_spec(task).metric
    summary = baseline_summary(task, "ddpg", base, session, env.record, wall, metric=metric)
    scored = (held_out_curve(model, base, snapshots.kept, steps, env.period, held_out_episodes, seed)
              if held_out_episodes else [])
    summary = summary.replace(**held_out_figures(scored, session, metric))
    write_baseline(out, summary, env.record)
    if session.held_out_every and scored:
        write_held_out(out, scored, metric)
    base.close()
    return summary
