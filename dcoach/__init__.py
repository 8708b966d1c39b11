"""Enhanced D-COACH: learning image-based policies from corrective advice.

The learner layer: it knows nothing of simulators, IK, viewers or devices. It sees arrays: an image
observation (H, W, C) uint8 (or a low-dimensional state (D,) float32), an action (A,) within per-dimension
bounds ([-1, 1]^A unless the action space says otherwise), and a correction h in {-1, 0, 1}^A.
"""

from dcoach.runtime import set_environment_defaults

set_environment_defaults()  # before the imports below load torch (and, through them, nothing of MuJoCo)

from dcoach.agent import (DCOACH_VARIANTS, STATE_VARIANTS, VARIANTS, AgentConfig, DCoachAgent, LearnStats,
                          PretrainStats, check_variant_observation)
from dcoach.coach import CoachAgent, CoachConfig, RBFPolicy
from dcoach.buffer import CorrectionsBuffer
from dcoach.checkpoint import load_policy, save_policy
from dcoach.errors import (ActionError, CheckpointError, ConfigError, DCoachError, DeviceError, ServoFault,
                           SessionError)
from dcoach.learners import Agent, make_agent
from dcoach.networks import (DCoachNetwork, Decoder, Encoder, NetworkConfig, PolicyHead, images_to_tensor,
                             observations_to_tensor)
from dcoach.teachers import SimulatedTeacher, TeacherConfig

__all__ = [
    "DCOACH_VARIANTS", "STATE_VARIANTS", "PretrainStats", "check_variant_observation", "CoachAgent", "CoachConfig",
    "RBFPolicy", "Agent", "make_agent", "observations_to_tensor", "VARIANTS", "AgentConfig", "DCoachAgent",
    "LearnStats", "CorrectionsBuffer", "load_policy", "save_policy", "ActionError", "CheckpointError", "ConfigError",
    "DCoachError", "DeviceError", "ServoFault", "SessionError", "DCoachNetwork",
    "Decoder", "Encoder", "NetworkConfig", "PolicyHead", "images_to_tensor", "SimulatedTeacher",
    "TeacherConfig",
]
