"""Named presets of the teaching settings: `tuned` (the defaults and each task's own table) and
`paper` (the paper's values where it gives them, the authors' reference code's where it is silent,
and the choices that have to be made per task, each marked with why).

A preset's table maps option destinations ('AgentConfig.replay_interval') to a `PresetValue`; the
commands lay it over the task's defaults, and an option given on the command line wins over both.
`python -m tasks.presets` prints every table side by side (docs/presets.md).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from dcoach.errors import ConfigError

PRESETS = ("tuned", "paper")
"""The presets every teaching command takes (--preset); tuned is the default."""
DEFAULT_PRESET = "tuned"


@dataclass(frozen=True)
class PresetValue:
    """One setting of a preset and where its value comes from."""

    value: Any
    source: str
    """'paper' (Perez-Dattari et al. 2019 give it), 'reference' (the authors' public code, where the
    paper is silent) or 'per task: why' (a choice neither fixes for this task)."""


PAPER_SOURCES = ("paper", "reference")


PAPER_COMMON: Mapping[str, PresetValue] = MappingProxyType({
    # The paper's method is A (a task's tuned default may be another variant).
    "AgentConfig.variant": PresetValue("A", "paper"),
    "AgentConfig.buffer_capacity": PresetValue(1000, "paper"),
    "AgentConfig.buffer_min_size": PresetValue(20, "paper"),
    "AgentConfig.replay_interval": PresetValue(10, "paper"),
    "AgentConfig.batch_size": PresetValue(8, "paper"),
    "TeacherConfig.alpha": PresetValue(0.6, "paper"),
    "TeacherConfig.tau": PresetValue(1.5e-5, "paper"),
    # The paper decides after each batch update; the window over which the reference averages the
    # errors is its own (it decides every 40 steps on the mean of the last 50).
    "AgentConfig.ae_check_interval": PresetValue(0, "paper"),
    "AgentConfig.ae_window": PresetValue(50, "reference"),
    "AgentConfig.optimizer": PresetValue("reference", "reference"),
    "AgentConfig.learning_rate": PresetValue(3e-3, "reference"),
    "AgentConfig.learning_rate_hold": PresetValue(0.0, "reference"),
    "AgentConfig.learning_rate_half_life": PresetValue(0.0, "reference"),
    "NetworkConfig.negative_slope": PresetValue(0.0, "reference"),
    "NetworkConfig.centred_input": PresetValue(False, "reference"),
    # The paper's batches are the stored images as they are, and its head reads the flattened latent.
    "AgentConfig.random_shift": PresetValue(0, "paper"),
    "NetworkConfig.encoder_output": PresetValue("flatten", "paper"),
    "NetworkConfig.keypoint_maps": PresetValue(0, "paper"),
})
"""The paper preset's settings that are the same for every task: the paper's buffer, batch,
replay and teacher; the reference code's optimisers (SGD on the policy, Adam on the autoencoder,
constant learning rates), plain ReLU encoder on [0, 1] pixels, and its averaging window; no
augmentation and the flattened latent, as the paper."""

ARM_E_WHY = ("per task: neither the paper nor the reference code gives e for the arm, and the reference's Car "
             "Racing e = 1 overshoots here: the tuned value (docs/presets.md#e)")
ARM_COLOUR_WHY = ("per task: colour images, where the reference turns them grey: in grey the red object "
                  "and the blue end-effector marker have the same luminance")


def preset_defaults(table: Mapping[str, PresetValue]) -> dict[str, Any]:
    """A preset's table as option defaults (destination -> value)."""
    return {dest: entry.value for dest, entry in table.items()}


def check_preset(name: str) -> str:
    """`name` if it is a preset, else ConfigError naming the presets."""
    if name not in PRESETS:
        raise ConfigError(f"unknown preset {name!r}; allowed: {', '.join(PRESETS)}")
    return name


__all__ = ["ARM_COLOUR_WHY", "ARM_E_WHY", "DEFAULT_PRESET", "PAPER_COMMON", "PRESETS", "PresetValue",
           "check_preset", "preset_defaults"]
