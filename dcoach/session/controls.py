"""What a human teacher can tell the loop besides corrections, and what the loop shows back."""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Protocol

import numpy as np


class Command(enum.Enum):
    """A teacher's command to the teaching loop."""

    PAUSE = "pause"
    """Pause the agent, or resume it."""
    RESET = "reset"
    """End the episode now and start the next one."""
    LEARNING = "learning"
    """Switch learning off to test the policy, or back on."""
    SAVE = "save"
    """Save the session now."""
    QUIT = "quit"
    """Save and end the session."""


@dataclass(frozen=True)
class LoopStatus:
    """The loop's state, as a teacher's display shows it."""

    time: float
    """Session time so far [s of teacher time]."""
    total: float
    """Session time asked for [s]."""
    paused: bool
    learning: bool
    """False while the policy is being tested (corrections are not learnt)."""
    corrections: int
    episode: int
    cost: float | None
    """Mean cost of the last 10 s, or None before the first step."""
    overruns: int
    """Steps that overran their control period so far."""
    h: np.ndarray | None
    """The last correction given (A,), or None."""
    message: str = ""
    """A passing note, e.g. 'saved'."""
    episode_return: float | None = None
    """A task without a cost (Car Racing): the current episode's return so far."""


class Controls(Protocol):
    """A human teacher's side of the loop: commands in, status out."""

    def poll(self) -> list[Command]:
        """Commands given since the last call (reads the keyboard; never blocks)."""

    def show(self, status: LoopStatus) -> None:
        """Show the loop's status (called every control period, paused or not)."""
