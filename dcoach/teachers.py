"""Simulated teachers: corrective advice computed from an oracle's action."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dcoach.errors import ConfigError


@dataclass(frozen=True)
class TeacherConfig:
    """The simulated teacher of the paper, with the reference code's optional imperfections."""

    alpha: float = 0.6
    """Feedback probability at step 0 (paper: 0.6)."""
    tau: float = 0.000015
    """Decay rate of the feedback probability per step (paper: 0.000015)."""
    dead_zone: float = 0.0
    """No correction on a dimension where |a_teacher - a_agent| is below this (0: none, as the paper)."""
    flip_probability: float = 0.0
    """Probability that each given sign is flipped, modelling teacher mistakes."""

    def __post_init__(self) -> None:
        if not 0.0 <= self.alpha <= 1.0:
            raise ConfigError(f"teacher alpha must lie in [0, 1], got {self.alpha}")
        if self.tau < 0.0:
            raise ConfigError(f"teacher tau must be >= 0, got {self.tau}")
        if self.dead_zone < 0.0:
            raise ConfigError(f"teacher dead_zone must be >= 0, got {self.dead_zone}")
        if not 0.0 <= self.flip_probability <= 1.0:
            raise ConfigError(f"teacher flip_probability must lie in [0, 1], got {self.flip_probability}")


class SimulatedTeacher:
    """h = sign(a_teacher - a_agent) per dimension, given with probability alpha * exp(-tau * t)."""

    def __init__(self, config: TeacherConfig, rng: np.random.Generator):
        self.config = config
        self.rng = rng

    def feedback_probability(self, step: int) -> float:
        """P_h at agent step `step`."""
        return self.config.alpha * math.exp(-self.config.tau * step)

    def feedback(self, agent_action: np.ndarray, teacher_action: np.ndarray, step: int) -> np.ndarray:
        """The correction h in {-1, 0, 1}^A (int8) for the agent's action at step `step`."""
        difference = np.asarray(teacher_action, dtype=np.float64) - np.asarray(agent_action, dtype=np.float64)
        # Both draws are made every step so that the random stream does not depend on the actions.
        given = self.rng.random() < self.feedback_probability(step)
        flips = self.rng.random(difference.shape) < self.config.flip_probability
        if not given:
            return np.zeros(difference.shape, dtype=np.int8)
        h = np.sign(difference)
        h[np.abs(difference) < self.config.dead_zone] = 0.0
        h[flips] *= -1.0
        return h.astype(np.int8)

    def demonstrate(self, previous_action: np.ndarray, teacher_action: np.ndarray) -> np.ndarray:
        """Basic D-COACH's demonstration: the teacher drives the arm with its own action (A,)."""
        return np.asarray(teacher_action, dtype=np.float32)

    def state_dict(self) -> dict:
        """The random generator's state, so that a resumed session draws what it would have drawn."""
        return {"rng": self.rng.bit_generator.state}

    def load_state_dict(self, state: dict) -> None:
        self.rng.bit_generator.state = state["rng"]
