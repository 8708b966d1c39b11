"""The original COACH (Celemin and Ruiz-del-Solar, 2015/2019), the paper's Algorithm 1.

A linear policy over radial basis functions of a low-dimensional state, and a model of the
teacher's feedback that sets the policy's learning rate. For each action dimension d, with the
normalised Gaussian features f(s) (F,):

    a_d = w_d . f(s)                                   (clipped to [-1, 1])
    on a correction h_d != 0:
        H_d(s) = psi_d . f(s)                           the human-feedback model's prediction
        psi_d <- psi_d + beta (h_d - H_d(s)) f(s)
        alpha_d = |psi_d . f(s)|                        with the updated psi: the learning rate
        w_d <- w_d + alpha_d e h_d f(s)

Where the teacher keeps correcting the same way, |H| grows toward 1 and the policy moves fast;
where the corrections alternate (the action is near its target), |H| shrinks and so do the steps.
Dimensions the teacher did not correct (h_d = 0) are left alone, as independent learners.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from dcoach.agent import LearnStats
from dcoach.config_io import config_from_dict, config_to_dict
from dcoach.credit import CreditedSteps
from dcoach.errors import ConfigError
from dcoach.networks import action_bounds, unit_bounds
from dcoach.variants import OfVariant, family

if TYPE_CHECKING:
    import gymnasium as gym


@dataclass(frozen=True)
class CoachConfig(OfVariant):
    """Hyperparameters of COACH (`--variant coach`, on `--obs state`)."""

    error_magnitude: float = field(default=5.0, metadata={"flag": "--coach-error-magnitude"})
    """e: the size of a correction. A step moves the action at s by alpha e |f(s)|^2, and the
    normalised features of a 4-D grid have |f|^2 of about 0.05, hence e well above 1 (reacher,
    10 min, 2 seeds: e = 1: 0.024 final cost, 3: 0.019, 5 (width 0.5): 0.013, 10: 0.017)."""
    human_learning_rate: float = field(default=0.3, metadata={"flag": "--coach-human-learning-rate"})
    """beta: learning rate of the feedback model H(s). H(s) predicts the teacher's feedback at s."""
    rbf_per_dimension: int = field(default=5, metadata={"flag": "--coach-rbf-per-dimension"})
    """Gaussian centres per covered state dimension. Evenly spaced over the observation space's
    bounds: F = this ** covered dimensions features."""
    rbf_width: float = field(default=0.5, metadata={"flag": "--coach-rbf-width"})
    """Width of each Gaussian, in centre spacings. The width is its standard deviation."""
    rbf_dimensions: str = field(default="", metadata={"flag": "--coach-rbf-dimensions"})
    """State dimensions the grid covers ('': all). Comma-separated indices; the arm tasks default to
    the four positions, 3,4,5,6, so the grid stays small."""

    def __post_init__(self) -> None:
        for name in ("error_magnitude", "human_learning_rate", "rbf_width"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"coach {name} must be a positive number, got {value}")
        if self.rbf_per_dimension < 2:
            raise ConfigError(f"coach rbf_per_dimension must be >= 2 centres, got {self.rbf_per_dimension}")
        self.dimensions  # parses, or raises ConfigError

    @property
    def dimensions(self) -> tuple[int, ...] | None:
        """The covered state dimensions, or None for all."""
        text = self.rbf_dimensions.strip()
        if not text:
            return None
        try:
            values = tuple(int(part) for part in text.split(","))
        except ValueError:
            raise ConfigError(f"coach rbf_dimensions must be comma-separated indices such as 3,4,5,6, "
                              f"got {self.rbf_dimensions!r}") from None
        if len(set(values)) != len(values) or min(values) < 0:
            raise ConfigError(f"coach rbf_dimensions must be distinct indices >= 0, got {self.rbf_dimensions!r}")
        return values

    variant: ClassVar[str] = "coach"
    """The variant whose learner this configures (`dcoach.variants`)."""

    demonstration_minutes = 0.0
    credit_window = 0.0
    """COACH here corrects the current step alone (credit assignment is the D-COACH variants')."""
    credit_start = 0.0

    def to_dict(self) -> dict:
        return {"variant": self.variant, **config_to_dict(self)}

    @classmethod
    def from_dict(cls, values: dict) -> "CoachConfig":
        return config_from_dict(cls, {k: v for k, v in values.items() if k != "variant"})


MAX_FEATURES = 100_000
"""More RBF features than this is refused: the grid grows as centres ** dimensions."""


class RBFPolicy:
    """a = clip(W f(s), -1, 1): a linear policy over normalised Gaussian features of the state.

    centres: (D', n) the centres along each covered dimension; widths (D',) their standard
    deviations; dimensions (D',) which state entries are covered; weights (A, n ** D').
    """

    def __init__(self, obs_shape: tuple[int], centres: np.ndarray, widths: np.ndarray, dimensions: np.ndarray,
                 weights: np.ndarray):
        self.obs_shape = tuple(int(v) for v in obs_shape)
        self.centres = np.asarray(centres, dtype=np.float64)
        self.widths = np.asarray(widths, dtype=np.float64)
        self.dimensions = np.asarray(dimensions, dtype=np.int64)
        self.weights = np.asarray(weights, dtype=np.float64)
        self.action_size = self.weights.shape[0]

    @classmethod
    def grid(cls, low: np.ndarray, high: np.ndarray, action_size: int, config: CoachConfig) -> "RBFPolicy":
        """Centres evenly spaced from `low` to `high` (the observation space's bounds (D,)) over
        the covered dimensions, all weights 0."""
        low, high = np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
        size = low.shape[0]
        dimensions = np.arange(size) if config.dimensions is None else np.array(config.dimensions)
        if dimensions.max() >= size:
            raise ConfigError(f"coach rbf_dimensions {config.rbf_dimensions!r} name a dimension beyond the "
                              f"state's {size} (indices 0 to {size - 1})")
        if not (np.all(np.isfinite(low[dimensions])) and np.all(np.isfinite(high[dimensions]))):
            raise ConfigError("COACH places its RBF grid within the observation space's bounds, which must be "
                              "finite on the covered dimensions")
        count = config.rbf_per_dimension ** len(dimensions)
        if count > MAX_FEATURES:
            raise ConfigError(f"{config.rbf_per_dimension} centres over {len(dimensions)} dimensions make {count} "
                              f"features, more than {MAX_FEATURES}: cover fewer dimensions (--coach-rbf-dimensions) "
                              "or fewer centres")
        centres = np.linspace(low[dimensions], high[dimensions], config.rbf_per_dimension, axis=1)  # (D', n)
        spacing = (high[dimensions] - low[dimensions]) / (config.rbf_per_dimension - 1)
        return cls((size,), centres, config.rbf_width * spacing, dimensions, np.zeros((action_size, count)))

    @property
    def feature_count(self) -> int:
        return self.weights.shape[1]

    def features(self, observation: np.ndarray) -> np.ndarray:
        """f(s) (F,): the products of per-dimension Gaussians over the grid, normalised to sum 1.

        The first covered dimension varies slowest (row-major over the grid)."""
        state = np.asarray(observation, dtype=np.float64)[self.dimensions]
        per_dimension = np.exp(-0.5 * ((state[:, None] - self.centres) / self.widths[:, None]) ** 2)  # (D', n)
        features = np.ones(1)
        for values in per_dimension:
            features = np.outer(features, values).ravel()
        return features / features.sum()

    def act(self, observation: np.ndarray) -> np.ndarray:
        """The action (A,) float32 in [-1, 1] for one state (D,)."""
        return np.clip(self.weights @ self.features(observation), -1.0, 1.0).astype(np.float32)

    def to_payload(self) -> dict:
        """The policy as plain arrays (a checkpoint's contents)."""
        return {"obs_shape": list(self.obs_shape), "centres": self.centres.copy(), "widths": self.widths.copy(),
                "dimensions": self.dimensions.copy(), "weights": self.weights.copy()}

    @classmethod
    def from_payload(cls, payload: dict) -> "RBFPolicy":
        return cls(tuple(payload["obs_shape"]), payload["centres"], payload["widths"], payload["dimensions"],
                   payload["weights"])


class CoachAgent:
    """COACH for state observations (D,) float32 and actions in [-1, 1]^A; the same surface as
    `DCoachAgent` for sessions (act, learn, label, step, state_dict...)."""

    def __init__(self, observation_low: np.ndarray, observation_high: np.ndarray, action_size: int,
                 config: CoachConfig = CoachConfig(), seed: int = 0):
        del seed  # COACH starts from zero weights and draws nothing at random
        self.config = config
        self.action_size = int(action_size)
        self.policy = RBFPolicy.grid(observation_low, observation_high, self.action_size, config)
        self.obs_shape = self.policy.obs_shape
        self.human_model = np.zeros_like(self.policy.weights)
        """psi (A, F): H_d(s) = psi_d . f(s) predicts the teacher's correction of dimension d."""
        self.step = 0
        self.updates = 0
        self.encoder_frozen = False
        self.ae_error = math.nan
        self.has_autoencoder = False
        self.pretrained = None

    @classmethod
    def for_space(cls, observation_space, action_size: int, config: CoachConfig = CoachConfig(),
                  seed: int = 0) -> "CoachAgent":
        """An agent whose RBF grid spans a Box observation space's bounds."""
        if len(observation_space.shape) != 1:
            raise ConfigError(f"COACH needs a state observation (D,), got shape {observation_space.shape}: "
                              "use --obs state")
        return cls(observation_space.low, observation_space.high, action_size, config, seed)

    @classmethod
    def from_spaces(cls, observation_space: gym.spaces.Box, action_space: gym.spaces.Box, config: object,
                    coach: CoachConfig = CoachConfig(), seed: int = 0) -> "CoachAgent":
        """The learner of COACH's spec (`VariantSpec.learner`): its settings are `coach` (the
        D-COACH agent's `config` unused); ConfigError unless the actions lie in [-1, 1]."""
        del config
        size, low, high = int(action_space.shape[0]), action_space.low, action_space.high
        if not unit_bounds(*action_bounds(size, low, high)):
            raise ConfigError(f"COACH learns actions in [-1, 1] per dimension; this task's bounds are {low} to "
                              f"{high}: use a D-COACH variant ({', '.join(family('D-COACH'))})")
        return cls.for_space(observation_space, size, coach, seed=seed)

    def act(self, observation: np.ndarray) -> np.ndarray:
        """The policy's action (A,) float32 in [-1, 1] for one state (D,)."""
        return self.policy.act(observation)

    def label(self, action: np.ndarray, h: np.ndarray) -> np.ndarray:
        """clip(a + e h) (A,) float32: where the correction points (logged; COACH learns from h)."""
        return np.clip(np.asarray(action, dtype=np.float32)
                       + self.config.error_magnitude * np.asarray(h, dtype=np.float32), -1.0, 1.0)

    def learn(self, observation: np.ndarray, action: np.ndarray, h: np.ndarray,
              credit: CreditedSteps | None = None) -> LearnStats:
        """Algorithm 1 for one step, with the teacher's correction h (A,) of `action` (credit
        assignment is not built for COACH: `credit` must be None)."""
        if credit is not None:
            raise ConfigError("COACH here learns from the current step alone; credit assignment is for D-COACH")
        h = np.asarray(h, dtype=np.float64)
        corrected = bool(np.any(h))
        if corrected:
            f = self.policy.features(observation)
            beta, e = self.config.human_learning_rate, self.config.error_magnitude
            for d in np.flatnonzero(h):
                predicted = self.human_model[d] @ f
                self.human_model[d] += beta * (h[d] - predicted) * f
                alpha = abs(self.human_model[d] @ f)
                self.policy.weights[d] += alpha * e * h[d] * f
            self.updates += 1
        self.step += 1
        return LearnStats(corrected=corrected, label=self.label(action, h) if corrected else None,
                          updates=int(corrected))

    def state_dict(self) -> dict:
        """Everything needed to continue exactly: the weights, the human model and the counters."""
        return copy.deepcopy({"config": self.config.to_dict(), "policy": self.policy.to_payload(),
                              "human_model": self.human_model, "step": self.step, "updates": self.updates})

    def load_state_dict(self, state: dict) -> None:
        """Restore a state saved by `state_dict` into an agent of the same space and config."""
        policy = RBFPolicy.from_payload(state["policy"])
        if policy.weights.shape != self.policy.weights.shape:
            raise ConfigError(f"saved COACH weights have shape {policy.weights.shape}, this agent's "
                              f"{self.policy.weights.shape}")
        self.policy = policy
        self.human_model = np.array(state["human_model"], dtype=np.float64)
        self.step = state["step"]
        self.updates = state["updates"]
