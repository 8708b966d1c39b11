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
from dcoach.teacher_noise import MAGNITUDE_LOW, TeacherNoise, largest_group, parse_groups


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

    direction_noise: float = field(default=0.0, metadata={"flag": "--teacher-direction-noise"})
    """Direction noise: turn corrections by this [deg]. Each correction turns toward a random
    direction orthogonal to it, its length kept (CLIC's oracle_teacher_noise); 0: none."""
    direction_bias: float = field(default=0.0, metadata={"flag": "--teacher-direction-bias"})
    """Bias of the direction noise [deg]. Added to its angle with a random sign per correction.
    CLIC's biased directional noise adds 15 (if_biased_directional_noise); 0: none."""
    magnitude_noise: float = field(default=0.0, metadata={"flag": "--teacher-magnitude-noise"})
    """Magnitude noise: scale by U(0.001, this). Each correction's length is scaled by a draw of it; CLIC's
    oracle_teacher_magnitude_noise_parameter; 0: none. A relative correction h keeps only the signs,
    so there it shows through the dead zone; an absolute one keeps it whole."""
    action_noise: float = field(default=0.0, metadata={"flag": "--teacher-action-noise"})
    """Gaussian noise on the teacher's action [x |d|]. Its sigma as a fraction of |d| = |a_teacher - a_agent|; CLIC's
    oracle_teacher_Gaussian_noise uses 0.5 (sigma |d|/2); 0: none."""
    feedback_groups: tuple[tuple[int, ...], ...] = field(
        default=(), metadata={"flag": "--teacher-partial", "parse": parse_groups, "metavar": "GROUPS"})
    """Partial feedback: dimension groups, e.g. 0|1,2. Groups of action dimensions, '|' between groups. Each correction
    covers only the group whose error is largest (a single group: always that one); the other
    dimensions get none. CLIC's oracle_teacher_only_one_dim; empty: every dimension."""
    feedback_threshold: float = field(default=0.0, metadata={"flag": "--teacher-threshold"})
    """Feedback threshold: none while |d| <= this. No correction is given; |d| = |a_teacher - a_agent|, Euclidean, over
    every dimension, on what the teacher saw before its noise [action units]; CLIC's tasks use 0.2
    or 0.1 (feedback_threshold); 0: none."""
    absolute: bool = field(default=False, metadata={"flag": "--teacher-absolute"})
    """Absolute corrections: the action itself. The teacher gives the action it wants, the label itself; the learner takes
    it in place of clip(a + e h), as HG-DAgger takes the teacher's action (CLIC's
    oracle_feedback_HGDagger); off: relative corrections h. Not with --teacher keyboard."""

    LEGACY_DEFAULTS: ClassVar[dict] = {"drives_late": False}
    """What a session saved before a setting existed had instead of today's default."""

    def __post_init__(self) -> None:
        if not 0.0 <= self.alpha <= 1.0:
            raise ConfigError(f"teacher alpha must lie in [0, 1], got {self.alpha}")
        if not 0.0 <= self.flip_probability <= 1.0:
            raise ConfigError(f"teacher flip_probability must lie in [0, 1], got {self.flip_probability}")
        for name in ("tau", "dead_zone", "delay", "delay_spread", "burst_seconds", "fatigue", "takeover", "handback",
                     "action_noise", "feedback_threshold"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ConfigError(f"teacher {name} must be a number >= 0, got {value}")
        if self.delay_spread and not self.delay:
            raise ConfigError("teacher delay_spread spreads a delay: give --teacher-delay too")
        for name in ("direction_noise", "direction_bias"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 <= value <= 180.0):
                raise ConfigError(f"teacher {name} is an angle in degrees from 0 to 180, got {value}")
        if self.direction_bias and not self.direction_noise:
            raise ConfigError("teacher direction_bias biases the direction noise: give --teacher-direction-noise too")
        if not (self.magnitude_noise == 0.0 or (math.isfinite(self.magnitude_noise)
                                                and self.magnitude_noise > MAGNITUDE_LOW)):
            raise ConfigError(f"teacher magnitude_noise is the upper end of the scale U({MAGNITUDE_LOW:g}, p): it must "
                              f"be 0 (none) or above {MAGNITUDE_LOW:g}, got {self.magnitude_noise}")
        dimensions = [d for group in self.feedback_groups for d in group]
        if (any(not group for group in self.feedback_groups) or any(not isinstance(d, int) or d < 0 for d in dimensions)
                or len(set(dimensions)) != len(dimensions)):
            raise ConfigError(f"teacher feedback_groups must be groups of action dimensions (integers >= 0, each in "
                              f"one group at most, e.g. 0|1,2), got {self.feedback_groups}")
        if self.handback > self.takeover:
            raise ConfigError(f"teacher handback ({self.handback}) must not exceed takeover ({self.takeover}): "
                              "the teacher hands back only once the agent is closer than when it took over")

    def check_action_size(self, size: int) -> None:
        """ConfigError if the partial feedback names a dimension that actions of `size` lack."""
        beyond = sorted(d for group in self.feedback_groups for d in group if d >= size)
        if beyond:
            raise ConfigError(f"--teacher-partial names action dimension {', '.join(map(str, beyond))}; this task's "
                              f"actions have {size} (0 to {size - 1})")

    @property
    def noisy(self) -> bool:
        """Whether the teacher draws noise for what it sees (direction, magnitude or action noise)."""
        return bool(self.direction_noise or self.magnitude_noise or self.action_noise)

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


ROUNDING = 1e-9
"""Below this fraction of |a_teacher - a_agent| a noisy teacher's correction of a dimension is
rounding residue, not a correction."""


class SimulatedTeacher:
    """h = sign(a_teacher - a_agent) per dimension, given with probability alpha * exp(-tau * t);
    with the imperfections of TeacherConfig (a delay, one dimension, bursts, fatigue, the CLIC
    repository's noise, threshold and partial feedback) if set; or, for absolute corrections
    (`give_action`), the action it wants.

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
        """The correction (A,) a burst holds (None until the burst's first correction)."""
        self.given = 0
        """Corrections given so far (for fatigue)."""
        self.in_control = False
        """hg-dagger: whether the teacher has taken over."""

    def feedback_probability(self, step: int) -> float:
        """P_h at agent step `step` (and after the corrections given so far, with fatigue)."""
        return self.config.alpha * math.exp(-self.config.tau * step - self.config.fatigue * self.given)

    def feedback(self, agent_action: np.ndarray, teacher_action: np.ndarray, step: int) -> np.ndarray:
        """The correction h in {-1, 0, 1}^A (int8) for the agent's action at step `step`: the signs
        of the correction the teacher gives (`_correction`)."""
        correction, _ = self._correction(agent_action, teacher_action, step)
        return np.sign(correction).astype(np.int8)

    def give_action(self, agent_action: np.ndarray, teacher_action: np.ndarray, step: int) -> np.ndarray | None:
        """Absolute correction: the action (A,) float32 the teacher gives for the agent's action at
        step `step`, or None when it gives none: the action it saw the agent take plus its
        correction where it corrects, the agent's action elsewhere (as CLIC's partial feedback keeps
        the agent's action on the dimensions it does not correct)."""
        correction, seen = self._correction(agent_action, teacher_action, step)
        if not np.any(correction):
            return None
        given = np.where(correction != 0.0, seen + correction, np.asarray(agent_action, dtype=np.float64))
        return given.astype(np.float32)

    def _correction(self, agent_action: np.ndarray, teacher_action: np.ndarray,
                    step: int) -> tuple[np.ndarray, np.ndarray]:
        """(correction (A,) float64, the agent's action the teacher saw (A,)): the difference the
        teacher acts on, after its noise, zero where it gives no correction, negated where it errs."""
        config = self.config
        agent_action = np.asarray(agent_action, dtype=np.float64)
        teacher_action = np.asarray(teacher_action, dtype=np.float64)
        none = np.zeros(agent_action.shape)
        if config.delay:
            self.history.append((agent_action, teacher_action))
        given = self._given(step)
        # The draws are made every step so that the random stream does not depend on the actions.
        flips = self.rng.random(agent_action.shape) < config.flip_probability
        delay_steps = self._delay_steps() if config.delay else 0
        noise = self._draw_noise(agent_action.size)
        if not given:
            return none, agent_action
        if config.burst_seconds and self.held is not None:
            return self.held, agent_action
        if delay_steps >= len(self.history) and config.delay:
            return none, agent_action  # nothing seen that long ago yet
        if config.delay:
            agent_action, teacher_action = self.history[-1 - delay_steps]
        difference = teacher_action - agent_action
        if config.feedback_threshold and not np.linalg.norm(difference) > config.feedback_threshold:
            return none, agent_action
        perceived = difference if noise is None else noise.apply(difference)
        # A rotation leaves rounding residue (cos 90 degrees is 6e-17): no sign is given for it.
        residue = 0.0 if noise is None else ROUNDING * float(np.linalg.norm(difference))
        kept = ((np.abs(perceived) >= config.dead_zone) & (np.abs(perceived) > residue)
                & largest_group(perceived, config.feedback_groups))
        if config.one_dimension and np.count_nonzero(kept) > 1:
            keep = int(np.argmax(np.abs(perceived) * kept))
            kept[np.arange(kept.size) != keep] = False
        correction = np.where(kept, perceived, 0.0)
        correction[flips] *= -1.0
        if np.any(correction):
            self.given += 1
            if config.burst_seconds:
                self.held = correction
        return correction, agent_action

    def _draw_noise(self, size: int) -> TeacherNoise | None:
        """This step's direction, magnitude and action noise for actions of `size` (None: the
        teacher has none, and draws nothing)."""
        config = self.config
        if not config.noisy:
            return None
        angle, towards = 0.0, None
        if config.direction_noise:
            towards = self.rng.standard_normal(size)
            degrees = config.direction_noise
            if config.direction_bias:
                degrees += config.direction_bias * (1.0 if self.rng.random() < 0.5 else -1.0)
            angle = math.radians(degrees)
        scale = float(self.rng.uniform(MAGNITUDE_LOW, config.magnitude_noise)) if config.magnitude_noise else 1.0
        action = config.action_noise * self.rng.standard_normal(size) if config.action_noise else None
        return TeacherNoise(angle, towards, scale, action)

    def intervene(self, agent_action: np.ndarray, teacher_action: np.ndarray, previous_action: np.ndarray,
                  step: int) -> np.ndarray | None:
        """hg-dagger: the oracle's action (A,) while the teacher is in control at this step, else
        None. It takes over when the two actions differ by more than `takeover` on some dimension
        and hands back once they differ by less than `handback` on all (with a delay: judged on
        what it saw then, and in control it drives with the oracle's action of then unless
        drives_late is off). With direction, magnitude or action noise it drives with the noisy
        action, and with partial feedback only the largest group's dimensions are its own."""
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
        noise = self._draw_noise(agent_action.size)
        if not self.in_control:
            return None
        driven = seen[1] if config.delay and config.drives_late and seen is not None else teacher_action
        if noise is not None or config.feedback_groups:
            # CLIC's HG-DAgger teacher: its noisy action, the agent's where partial feedback does not reach.
            perceived = driven - agent_action if noise is None else noise.apply(driven - agent_action)
            driven = np.where(largest_group(perceived, config.feedback_groups), agent_action + perceived, agent_action)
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
        self.held = None if held is None else np.asarray(held, dtype=np.float64)
        self.history.clear()
        self.history.extend((np.asarray(a), np.asarray(t)) for a, t in state.get("history", []))
