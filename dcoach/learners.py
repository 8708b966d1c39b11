"""What a session asks of a learner (`Agent`), and the learner of a variant (`make_agent`: its spec's factory)."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import gymnasium as gym
import numpy as np

from dcoach.agent import AgentConfig, LearnStats, PretrainStats
from dcoach.checkpoint import Policy
from dcoach.coach import CoachConfig
from dcoach.credit import CreditedSteps
from dcoach.variants import VariantSpec, variant_spec

class LearnerConfig(Protocol):
    """What the session and the summaries read of a learner's settings (AgentConfig, CoachConfig)."""

    @property
    def variant(self) -> str: ...

    @property
    def spec(self) -> VariantSpec:
        """The variant's spec (`dcoach.variants`)."""

    @property
    def uses_autoencoder(self) -> bool: ...

    @property
    def demonstrates(self) -> bool:
        """Whether the session opens with a demonstration (basic D-COACH)."""

    @property
    def demonstration_minutes(self) -> float: ...

    @property
    def intervenes(self) -> bool:
        """Whether the teacher takes over instead of correcting (HG-DAgger)."""

    @property
    def credit_window(self) -> float:
        """Credit assignment's longest delay [s] (0: none)."""

    @property
    def credit_start(self) -> float:
        """Credit assignment's shortest delay [s]."""

    def to_dict(self) -> dict: ...


class Agent(Protocol):
    """A learner a session teaches: D-COACH (`DCoachAgent`, variants A, B, C, basic) and COACH
    (`CoachAgent`) both are one. DCoachAgent adds what only an autoencoder has (`reconstruct`,
    and basic's `pretrain_autoencoder`), called where `config.uses_autoencoder` or
    `config.demonstrates` says so."""

    config: LearnerConfig
    obs_shape: tuple[int, ...]
    action_size: int
    step: int
    """Agent steps so far (the feedback schedule and freezing follow it)."""
    encoder_frozen: bool
    pretrained: PretrainStats | None
    """basic D-COACH: what the autoencoder's pre-training did (None before it, and for the others)."""

    @property
    def ae_error(self) -> float:
        """Recent reconstruction error, NaN without an autoencoder."""

    @property
    def has_autoencoder(self) -> bool: ...

    @property
    def policy(self) -> Policy:
        """What a policy checkpoint holds."""

    def act(self, observation: np.ndarray) -> np.ndarray: ...

    def learn(self, observation: np.ndarray, action: np.ndarray, h: np.ndarray,
              credit: CreditedSteps | None = None) -> LearnStats:
        """One step of the learner's algorithm on the correction h (A,) of `action` at `observation`
        (with `credit`: given to those past steps instead, credit assignment)."""

    def state_dict(self) -> dict: ...

    def load_state_dict(self, state: dict) -> None: ...


@runtime_checkable
class LabelLearner(Protocol):
    """A learner that learns from labels made elsewhere: a variant whose teacher takes over
    (its actions are the labels) needs one, and replay rebuilds one from a log's labels."""

    def learn_from_label(self, observation: np.ndarray | None, label: np.ndarray | None) -> LearnStats:
        """One step of the algorithm with its label already made (None: the step was not corrected)."""

    def learn_from_labels(self, observations: np.ndarray, labels: np.ndarray, weights: np.ndarray) -> LearnStats:
        """One step for a credited correction: its labelled steps (n, ...), (n, A), weights (n,)."""


def make_agent(observation_space: gym.spaces.Box, action_space: gym.spaces.Box | int, config: AgentConfig,
               coach: CoachConfig = CoachConfig(), seed: int = 0) -> Agent:
    """The learner of `config.variant` (its spec's factory) for observations of `observation_space`
    (images (H, W, C) or states (D,)) and actions of `action_space` (a Box: its bounds per
    dimension; a size A: [-1, 1]^A); a variant that cannot learn on them raises ConfigError saying
    which can."""
    spec = variant_spec(config.variant)
    spec.check_observation("state" if len(observation_space.shape) == 1 else "image")
    if not isinstance(action_space, gym.spaces.Box):
        action_space = gym.spaces.Box(-1.0, 1.0, (int(action_space),), np.float32)
    return spec.learner(observation_space, action_space, config, coach, seed)
