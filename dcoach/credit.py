"""Credit assignment for delayed feedback: a correction is applied to a window of past steps.

A person corrects what they saw a few hundred milliseconds ago. The original COACH (Celemin and
Ruiz-del-Solar 2019), after TAMER (Knox and Stone 2009), spreads each correction over the steps
that preceded it, each weighted by the probability that the teacher was reacting to it; D-COACH
gives it to the current step alone. `CreditWindow` is that delay distribution over steps, and
`CreditHistory` the session's recent (observation, action) pairs it is applied to.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from dcoach.errors import ConfigError


class CreditedSteps(NamedTuple):
    """The steps one correction is credited to, newest first."""

    observations: np.ndarray
    """(n, H, W, C) uint8 images, or (n, D) states."""
    actions: np.ndarray
    """(n, A) the actions the agent took on them."""
    weights: np.ndarray
    """(n,) float32, summing to 1: the share of the correction each step gets."""


@dataclass(frozen=True)
class CreditWindow:
    """A uniform delay distribution over [start, window] seconds before the correction (TAMER's
    choice, 0.2-0.8 s there), turned into weights of past control steps."""

    window: float
    """The longest delay credited [s] (> 0)."""
    start: float
    """The shortest delay credited [s] (>= 0, at most window)."""
    period: float
    """The control period [s]."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.window) and self.window > 0):
            raise ConfigError(f"credit_window must be a number of seconds > 0, got {self.window}")
        if not (math.isfinite(self.start) and 0.0 <= self.start <= self.window):
            raise ConfigError(f"credit_start must lie in [0, credit_window] = [0, {self.window}] s, got {self.start}")
        if not self.period > 0:
            raise ConfigError(f"the control period must be > 0, got {self.period}")

    @property
    def steps(self) -> int:
        """How many past steps the history keeps: delays 0 to window."""
        return int(round(self.window / self.period)) + 1

    def weights(self) -> np.ndarray:
        """(steps,) float64 weight of the step k steps back (k = 0: the current step): the share of
        [start, window] that step's period [k - 1/2, k + 1/2] * period covers, summing to 1."""
        k = np.arange(self.steps, dtype=np.float64)
        low = np.maximum((k - 0.5) * self.period, self.start)
        high = np.minimum((k + 0.5) * self.period, self.window)
        covered = np.maximum(0.0, high - low)
        if covered.sum() == 0.0:  # start == window: the one step that delay falls on
            covered[int(round(self.start / self.period))] = 1.0
        return covered / covered.sum()


class CreditHistory:
    """The current episode's last `window.steps` (observation, action) pairs, newest last."""

    def __init__(self, window: CreditWindow):
        self.window = window
        self._weights = window.weights()
        self.steps: deque[tuple[np.ndarray, np.ndarray]] = deque(maxlen=window.steps)

    def push(self, observation: np.ndarray, action: np.ndarray) -> None:
        """Remember the step just taken (before its correction is credited)."""
        self.steps.append((np.array(observation), np.asarray(action, dtype=np.float32).copy()))

    def clear(self) -> None:
        """Forget every step: a new episode starts (a correction never reaches into the last one)."""
        self.steps.clear()

    def credited(self) -> CreditedSteps | None:
        """The remembered steps that get credit, newest first, their weights renormalised over
        what the episode has had so far; None if none of them gets any."""
        count = len(self.steps)
        weights = self._weights[:count]
        chosen = np.flatnonzero(weights > 0)
        if chosen.size == 0:
            return None
        newest_first = [self.steps[count - 1 - k] for k in chosen]
        share = weights[chosen] / weights[chosen].sum()
        return CreditedSteps(np.stack([observation for observation, _ in newest_first]),
                             np.stack([action for _, action in newest_first]), share.astype(np.float32))

    def state_dict(self) -> dict:
        return {"steps": [(observation, action) for observation, action in self.steps]}

    def load_state_dict(self, state: dict) -> None:
        self.steps.clear()
        for observation, action in state["steps"]:
            self.push(np.asarray(observation), np.asarray(action))
