"""Which learner a variant is: `DCoachAgent` for D-COACH (A, B, C, basic), `CoachAgent` for COACH."""

from __future__ import annotations

from typing import Protocol

import gymnasium as gym
import numpy as np

from dcoach.agent import DCOACH_VARIANTS, AgentConfig, DCoachAgent, LearnStats, PretrainStats, check_variant_observation  # noqa: F401
from dcoach.checkpoint import Policy
from dcoach.coach import CoachAgent, CoachConfig
from dcoach.credit import CreditedSteps
from dcoach.errors import ConfigError
from dcoach.networks import action_bounds, unit_bounds

class LearnerConfig(Protocol):
    """What the session and the summaries read of a learner's settings (AgentConfig, CoachConfig)."""

    @property
    def variant(self) -> str: ...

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


def make_agent(observation_space: gym.spaces.Box, action_space: gym.spaces.Box | int, config: AgentConfig,
               coach: CoachConfig = CoachConfig(), seed: int = 0) -> Agent:
    """The learner of `config.variant` for observations of `observation_space` (images (H, W, C)
    or states (D,)) and actions of `action_space` (a Box: its bounds per dimension; a size A:
    [-1, 1]^A); a variant that cannot learn on them raises ConfigError saying which can."""
    shape = tuple(observation_space.shape)
    check_variant_observation(config.variant, "state" if len(shape) == 1 else "image")
    if isinstance(action_space, gym.spaces.Box):
        action_size, low, high = int(action_space.shape[0]), action_space.low, action_space.high
    else:
        action_size, low, high = int(action_space), None, None
    if config.variant == "coach":
        if low is not None and not unit_bounds(*action_bounds(action_size, low, high)):
            raise ConfigError(f"COACH learns actions in [-1, 1] per dimension; this task's bounds are {low} to "
                              f"{high}: use a D-COACH variant ({', '.join(DCOACH_VARIANTS)})")
        return CoachAgent.for_space(observation_space, action_size, coach, seed=seed)
    return DCoachAgent(shape, action_size, config, seed=seed, action_low=low, action_high=high)
