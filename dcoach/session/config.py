"""Settings of a teaching session."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

from dcoach.errors import ConfigError


@dataclass(frozen=True)
class SessionConfig:
    """How long a session runs and how it reports."""

    minutes: float = 10.0
    """Teacher time: simulated minutes of interaction."""
    seed: int = 0
    """Seed of everything random in the session. It seeds the episodes, the network, the buffer's
    sampling and the teacher."""
    progress_seconds: float = 60.0
    """Simulated seconds between progress lines."""
    final_seconds: float = 60.0
    """Final cost: mean over the last this many seconds. Simulated seconds, counted back from the
    session's end."""
    success_seconds: float = 180.0
    """Success rate, final return: over the last [s]. For a task scored by episodes: the episodes that
    ended in this last stretch of simulated time."""
    torch_threads: int = 1
    """CPU threads for PyTorch (0: one per core). One is as fast on a quiet machine and keeps its
    speed beside other busy processes (docs/results.md, "Sessions under load")."""
    save_seconds: float = 30.0
    """With --session: wall seconds between saves. The session is saved whenever it exits, too."""
    quiet: bool = False
    """Print only the final summary line."""
    held_out_episodes: int = 0
    """Episodes the final policy runs alone at the end. In simulation, with no teacher and no
    learning; their figure is held_out_cost or held_out_return in summary.json (0: none)."""
    held_out_every: float = 0.0
    """Score the policy alone every this many minutes. Copies of the policy kept every so many
    simulated minutes of teacher time, from minute 0, are scored after the session on the final
    policy's held-out episodes: held_out.csv and summary.json's held_out_curve (0: the end only)."""

    def __post_init__(self) -> None:
        if self.seed < 0:  # numpy's generators take no negative seed
            raise ConfigError(f"seed must be an integer >= 0, got {self.seed}")
        if not (math.isfinite(self.minutes) and self.minutes > 0):
            raise ConfigError(f"minutes must be a positive number, got {self.minutes}")
        if min(self.progress_seconds, self.final_seconds, self.success_seconds, self.save_seconds) <= 0:
            raise ConfigError("progress_seconds, final_seconds, success_seconds and save_seconds must be > 0")
        if self.held_out_episodes < 0:
            raise ConfigError(f"held_out_episodes must be >= 0 (0: none), got {self.held_out_episodes}")
        if not (math.isfinite(self.held_out_every) and self.held_out_every >= 0):
            raise ConfigError(f"held_out_every must be a number of minutes >= 0 (0: the end only), got "
                              f"{self.held_out_every}")
        if self.held_out_every and not self.held_out_episodes:
            raise ConfigError("held_out_every (--held-out-every) scores the policy on the held-out episodes: it "
                              "needs held_out_episodes (--held-out-episodes N) of at least 1")
        if self.torch_threads < 0:
            raise ConfigError(f"torch_threads must be >= 0 (0: one per core), got {self.torch_threads}")

    @property
    def threads(self) -> int:
        """PyTorch threads to use."""
        return self.torch_threads or os.cpu_count() or 1

    @property
    def seconds(self) -> float:
        """Teacher time in simulated seconds."""
        return 60.0 * self.minutes
