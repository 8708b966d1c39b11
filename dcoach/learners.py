"""Which learner a variant is: `DCoachAgent` for D-COACH (A, B, C, basic), `CoachAgent` for COACH."""

from __future__ import annotations

import gymnasium as gym

from dcoach.agent import AgentConfig, DCoachAgent, check_variant_observation
from dcoach.coach import CoachAgent, CoachConfig

Agent = DCoachAgent | CoachAgent
"""Either learner: both act, learn(observation, action, h), and save and restore their state."""


def make_agent(observation_space: gym.spaces.Box, action_size: int, config: AgentConfig,
               coach: CoachConfig = CoachConfig(), seed: int = 0) -> Agent:
    """The learner of `config.variant` for observations of `observation_space` (images (H, W, C)
    or states (D,)); a variant that cannot learn on them raises ConfigError saying which can."""
    shape = tuple(observation_space.shape)
    check_variant_observation(config.variant, "state" if len(shape) == 1 else "image")
    if config.variant == "coach":
        return CoachAgent.for_space(observation_space, action_size, coach, seed=seed)
    return DCoachAgent(shape, action_size, config, seed=seed)
