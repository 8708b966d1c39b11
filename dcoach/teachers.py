"""Simulated teachers: corrective advice computed from an oracle's action."""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, ClassVar

import numpy as np

from dcoach.errors import ConfigError


@dataclass(frozen=True)
class TeacherConfig:
    """The simulated teacher of the paper, with imperfections that make it behave more like a
    person (all off by default: the paper's teacher)."""

    alpha: float = 0.6
    """Feedback probability at step 0 (paper: 0.6)."""
    tau: float = 0.000015
    """Decay of the feedback probability per step. The paper's: 0.000015."""
    dead_zone: float = 0.0
    """No correction where the error is below this. Per dimension, on |a_teacher - a_agent| (0: none,
    as the paper)."""
    flip_probability: float = 0.0
    """Probability that each given sign is flipped. It models teacher mistakes."""
    delay: float = field(default=0.0, metadata={"flag": "--teacher-delay"})
    """Reaction delay of each correction [s]. A correction is computed from what the teacher saw (the
    agent's and the oracle's actions) this long before it arrives; 0: at once, as the paper's teacher."""
    delay_spread: float = field(default=0.0, metadata={"flag": "--teacher-delay-spread"})
    """Sigma of the log-normal delay (0: fixed). Each correction's delay is drawn from that
    log-normal."""
    one_dimension: bool = field(default=False, metadata={"flag": "--teacher-one-dimension"})
    """Correct one dimension only, the worse one. As a person pressing one arrow key does."""
    burst_seconds: float = field(default=0.0, metadata={"flag": "--teacher-bursts"})
    """Mean length of bursts of corrections [s]. A burst is a key held, then a pause, at the same mean
    rate as P_h (a burst holds its first correction); 0: independent draws every step."""
    fatigue: float = 0.0
    """Fatigue: P_h falls with each correction given. It is multiplied by exp(-fatigue * corrections
    already given), besides tau's decay (0: none)."""
    takeover: float = field(default=0.3, metadata={"flag": "--teacher-takeover"})
    """hg-dagger: take over beyond this difference. The teacher takes over when its action and the
    agent's differ by more than this on some dimension [action units]; with a delay, as it saw them
    then."""
    handback: float = field(default=0.1, metadata={"flag": "--teacher-handback"})
    """hg-dagger: hand back below this difference. Control goes back to the agent once the actions
    differ by less than this on every dimension."""
    drives_late: bool = field(default=True, metadata={"flag": "--teacher-drives-late"})
    """hg-dagger with a delay: drive with late actions. In control, the teacher drives with the
    oracle's action it saw then (a hand lags the eyes); off: with the present one, so that only taking
    over and handing back are late."""

    LEGACY_DEFAULTS: ClassVar[dict] = {"drives_late": False}
    """What a session saved before a setting existed had instead of today's default."""

    def __post_init__(self) -> None:
        if not 0.0 <= self.alpha <= 1.0:
            raise ConfigError(f"teacher alpha must lie in [0, 1], got {self.alpha}")
        if not 0.0 <= self.flip_probability <= 1.0:
            raise ConfigError(f"teacher flip_probability must lie in [0, 1], got {self.flip_probability}")
        for name in ("tau", "dead_zone", "delay", "delay_spread", "burst_seconds", "fatigue", "takeover", "handback"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ConfigError(f"teacher {name} must be a number >= 0, got {value}")
        if self.delay_spread and not self.delay:
            raise ConfigError("teacher delay_spread spreads a delay: give --teacher-delay too")
        if self.handback > self.takeover:
            raise ConfigError(f"teacher handback ({self.handback}) must not exceed takeover ({self.takeover}): "
                              "the teacher hands back only once the agent is closer than when it took over")

    @property
    def max_delay(self) -> float:
        """The longest delay a correction can have [s] (log-normal draws are capped at 3 sigma)."""
        return self.delay * math.exp(3.0 * self.delay_spread)


HUMAN_TEACHER: Mapping[str, tuple[Any, str]] = MappingProxyType({
    "delay": (0.4, "choice reaction time to a visual error with 2-4 possible responses: 0.35-0.45 s "
                   "(Hick 1952; simple reactions take 0.2-0.25 s, Welford 1980)"),
    "delay_spread": (0.3, "reaction times are skewed to the right, close to log-normal (Luce 1986); "
                          "sigma 0.3 puts 90% of the delays between 0.25 and 0.65 s"),
    "one_dimension": (True, "arrow keys: one pressed at a time for most corrections"),
    "burst_seconds": (0.5, "assumed: a key held for a few control steps; no study measures holds in corrective teaching"),
    "flip_probability": (0.05, "error rates of 2-5% in fast choice-reaction tasks (the speed-accuracy trade-off)"),
    "dead_zone": (0.05, "assumed: errors under about 6 mm (11 px of the full frame) go unnoticed"),
})
"""--teacher-preset human: each value with where it comes from."""
TEACHER_PRESETS: Mapping[str, Mapping[str, tuple[Any, str]]] = MappingProxyType(
    {"ideal": MappingProxyType({}), "human": HUMAN_TEACHER})
"""The simulated teacher's presets: ideal (the paper's) and human."""


class SimulatedTeacher:
    """h = sign(a_teacher - a_agent) per dimension, given with probability alpha * exp(-tau * t);
    with the imperfections of TeacherConfig (a delay, one dimension, bursts, fatigue) if set.

    period: the control period [s], to turn the delay and burst lengths into steps."""

    def __init__(self, config: TeacherConfig, rng: np.random.Generator, period: float = 0.1):
        self.config = config
        self.rng = rng
        self.period = period
        self.history: deque[tuple[np.ndarray, np.ndarray]] = deque(
            maxlen=int(math.ceil(config.max_delay / period)) + 1)
        """(agent action, oracle action) of the last steps, newest last: what a delayed teacher saw."""
        self.in_burst = False
        self.held: np.ndarray | None = None
        """The correction a burst holds (None until the burst's first correction)."""
        self.given = 0
        """Corrections given so far (for fatigue)."""
        self.in_control = False
        """hg-dagger: whether the teacher has taken over."""

    def feedback_probability(self, step: int) -> float:
        """P_h at agent step `step` (and after the corrections given so far, with fatigue)."""
        return self.config.alpha * math.exp(-self.config.tau * step - self.config.fatigue * self.given)

    def feedback(self, agent_action: np.ndarray, teacher_action: np.ndarray, step: int) -> np.ndarray:
        """The correction h in {-1, 0, 1}^A (int8) for the agent's action at step `step`."""
        config = self.config
        agent_action = np.asarray(agent_action, dtype=np.float64)
        teacher_action = np.asarray(teacher_action, dtype=np.float64)
        if config.delay:
            self.history.append((agent_action, teacher_action))
        given = self._given(step)
        # The draws are made every step so that the random stream does not depend on the actions.
        flips = self.rng.random(agent_action.shape) < config.flip_probability
        delay_steps = self._delay_steps() if config.delay else 0
        if not given:
            return np.zeros(agent_action.shape, dtype=np.int8)
        if config.burst_seconds and self.held is not None:
            return self.held
        if delay_steps >= len(self.history) and config.delay:
            return np.zeros(agent_action.shape, dtype=np.int8)  # nothing seen that long ago yet
        if config.delay:
            agent_action, teacher_action = self.history[-1 - delay_steps]
        difference = teacher_action - agent_action
        h = np.sign(difference)
        h[np.abs(difference) < config.dead_zone] = 0.0
        if config.one_dimension and np.count_nonzero(h) > 1:
            keep = int(np.argmax(np.abs(difference) * (h != 0)))
            h[np.arange(h.size) != keep] = 0.0
        h[flips] *= -1.0
        h = h.astype(np.int8)
        if np.any(h):
            self.given += 1
            if config.burst_seconds:
                self.held = h
        return h

    def intervene(self, agent_action: np.ndarray, teacher_action: np.ndarray, previous_action: np.ndarray,
                  step: int) -> np.ndarray | None:
        """hg-dagger: the oracle's action (A,) while the teacher is in control at this step, else
        None. It takes over when the two actions differ by more than `takeover` on some dimension
        and hands back once they differ by less than `handback` on all (with a delay: judged on
        what it saw then, and in control it drives with the oracle's action of then unless
        drives_late is off)."""
        config = self.config
        agent_action = np.asarray(agent_action, dtype=np.float64)
        teacher_action = np.asarray(teacher_action, dtype=np.float64)
        seen = (agent_action, teacher_action)
        if config.delay:
            self.history.append(seen)
            delay_steps = self._delay_steps()
            seen = self.history[-1 - delay_steps] if delay_steps < len(self.history) else None
        if seen is not None:
            gap = float(np.max(np.abs(seen[1] - seen[0])))
            self.in_control = gap > (config.handback if self.in_control else config.takeover)
        if not self.in_control:
            return None
        driven = seen[1] if config.delay and config.drives_late and seen is not None else teacher_action
        return np.asarray(driven, dtype=np.float32)

    def _given(self, step: int) -> bool:
        """Whether the teacher corrects at this step: an independent draw with probability P_h, or
        with bursts a two-state chain whose share of steps in bursts is P_h and whose bursts last
        burst_seconds on average."""
        probability = self.feedback_probability(step)
        draw = self.rng.random()
        if not self.config.burst_seconds:
            return draw < probability
        end = min(1.0, self.period / self.config.burst_seconds)
        if self.in_burst:
            self.in_burst = draw >= end
        else:
            start = min(1.0, end * probability / max(1e-12, 1.0 - probability))
            self.in_burst = draw < start
        if not self.in_burst:
            self.held = None
        return self.in_burst

    def _delay_steps(self) -> int:
        """This step's delay in control steps (a log-normal draw around the delay, if spread)."""
        config = self.config
        delay = config.delay
        if config.delay_spread:
            delay = min(config.max_delay, delay * math.exp(config.delay_spread * float(self.rng.standard_normal())))
        return int(round(delay / self.period))

    def demonstrate(self, previous_action: np.ndarray, teacher_action: np.ndarray) -> np.ndarray:
        """Basic D-COACH's demonstration: the teacher drives the arm with its own action (A,)."""
        return np.asarray(teacher_action, dtype=np.float32)

    def state_dict(self) -> dict:
        """The random generator's state and what the teacher remembers (what it saw, a burst, the
        corrections given), so that a resumed session continues exactly."""
        return {"rng": self.rng.bit_generator.state, "in_burst": self.in_burst, "given": self.given,
                "in_control": self.in_control,
                "held": None if self.held is None else self.held.tolist(),
                "history": [(a.tolist(), t.tolist()) for a, t in self.history]}

    def load_state_dict(self, state: dict) -> None:
        self.rng.bit_generator.state = state["rng"]
        self.in_burst = state.get("in_burst", False)
        self.given = state.get("given", 0)
        self.in_control = state.get("in_control", False)
        held = state.get("held")
        self.held = None if held is None else np.asarray(held, dtype=np.int8)
        self.history.clear()
        self.history.extend((np.asarray(a), np.asarray(t)) for a, t in state.get("history", []))
