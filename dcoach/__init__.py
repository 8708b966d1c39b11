"""Enhanced D-COACH: learning image-based policies from corrective advice.

The learner layer: it knows nothing of simulators, IK, viewers or devices. It sees arrays: an image
observation (H, W, C) uint8, an action in [-1, 1]^A, and a correction h in {-1, 0, 1}^A.
"""

from dcoach.agent import VARIANTS, AgentConfig, DCoachAgent, LearnStats
from dcoach.buffer import CorrectionsBuffer
from dcoach.checkpoint import load_policy, save_policy
from dcoach.errors import (ActionError, CheckpointError, ConfigError, DCoachError, DeviceError, ServoFault,
                           SessionError)
from dcoach.networks import DCoachNetwork, Decoder, Encoder, NetworkConfig, PolicyHead, images_to_tensor
from dcoach.teachers import SimulatedTeacher, TeacherConfig

__all__ = [
    "VARIANTS", "AgentConfig", "DCoachAgent", "LearnStats", "CorrectionsBuffer", "load_policy",
    "save_policy", "ActionError", "CheckpointError", "ConfigError", "DCoachError", "DeviceError", "ServoFault", "SessionError", "DCoachNetwork",
    "Decoder", "Encoder", "NetworkConfig", "PolicyHead", "images_to_tensor", "SimulatedTeacher",
    "TeacherConfig",
]
