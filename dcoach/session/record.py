"""What a session did, step by step, and the seeds of its episodes."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np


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
    overruns: list[tuple[int, float]] = field(default_factory=list)
    """Paced sessions: (step, its wall time [s]) of every step that overran its control period."""
    demonstration: list[bool] = field(default_factory=list)
    """Whether the step was part of basic D-COACH's demonstration (the teacher acting itself)."""

    def add_step(self, time: float, cost: float, corrected: bool, episode: int, episode_step: int,
                 demonstration: bool = False) -> None:
        """Append one step's entries (step_seconds is appended by whoever times the step)."""
        self.demonstration.append(demonstration)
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
        return record

    @property
    def demonstration_seconds(self) -> float:
        """Teacher time spent demonstrating [s] (basic D-COACH; 0 otherwise)."""
        steps = int(np.sum(self.demonstration))
        return self.time[steps - 1] if steps else 0.0
