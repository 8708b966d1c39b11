"""Enhanced D-COACH: learning image-based policies from corrective advice.

The learner layer: it knows nothing of simulators, IK, viewers or devices. It sees arrays: an image
observation (H, W, C) uint8 (or a low-dimensional state (D,) float32), an action (A,) within per-dimension
bounds ([-1, 1]^A unless the action space says otherwise), and a correction h in {-1, 0, 1}^A.

The names below are imported when first used (PEP 562), so that importing a package that needs none
of the learner (`dcoach.arm`: the env, the emulator, the serial driver) loads no torch.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from dcoach.runtime import set_environment_defaults

set_environment_defaults()  # before anything loads torch (and, through it, OpenMP)

_EXPORTS: dict[str, str] = {
    **dict.fromkeys(("AgentConfig", "DCoachAgent", "LearnStats", "PretrainStats"), "dcoach.agent"),
    **dict.fromkeys(("CoachAgent", "CoachConfig", "RBFPolicy"), "dcoach.coach"),
    "CorrectionsBuffer": "dcoach.buffer",
    "random_shift": "dcoach.augmentation",
    **dict.fromkeys(("load_policy", "save_policy"), "dcoach.checkpoint"),
    **dict.fromkeys(("ActionError", "CheckpointError", "ConfigError", "DatasetError", "DCoachError", "DeviceError",
                     "FolderError", "SaveError", "ServoFault", "SessionError"), "dcoach.errors"),
    **dict.fromkeys(("Agent", "make_agent"), "dcoach.learners"),
    **dict.fromkeys(("DCoachNetwork", "Decoder", "Encoder", "NetworkConfig", "PolicyHead", "SpatialSoftmax",
                     "images_to_tensor", "observations_to_tensor"), "dcoach.networks"),
    **dict.fromkeys(("SimulatedTeacher", "TeacherConfig"), "dcoach.teachers"),
    **dict.fromkeys(("VariantSpec", "register_variant", "variant_names", "variant_spec"), "dcoach.variants"),
}
"""Each public name and the module that defines it."""

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'dcoach' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})


if TYPE_CHECKING:  # for type checkers and IDEs: the same names, eagerly
    from dcoach.agent import AgentConfig, DCoachAgent, LearnStats, PretrainStats
    from dcoach.augmentation import random_shift
    from dcoach.buffer import CorrectionsBuffer
    from dcoach.checkpoint import load_policy, save_policy
    from dcoach.coach import CoachAgent, CoachConfig, RBFPolicy
    from dcoach.errors import (ActionError, CheckpointError, ConfigError, DatasetError, DCoachError, DeviceError,
                               FolderError, SaveError, ServoFault, SessionError)
    from dcoach.learners import Agent, make_agent
    from dcoach.networks import (DCoachNetwork, Decoder, Encoder, NetworkConfig, PolicyHead, SpatialSoftmax,
                                 images_to_tensor, observations_to_tensor)
    from dcoach.teachers import SimulatedTeacher, TeacherConfig
    from dcoach.variants import VariantSpec, register_variant, variant_names, variant_spec
