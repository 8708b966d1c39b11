"""What a teaching session needs of an environment, beyond gymnasium's Env API.

The arm's `ArmEnv` answers it; any other environment (Car Racing, a test's toy) is taught by
answering it too, itself or through a wrapper.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np

from dcoach.errors import ConfigError


@runtime_checkable
class TeachableEnv(Protocol):
    """An environment a session can teach: gymnasium's Env, and these.

    Its step's `info` holds 'teacher_action' (the oracle's action (A,)) and, for a task scored by a
    cost, 'cost' (the step's figure of merit; a task scored by its return, Car Racing, has none and
    the session sums the rewards); 'success' at the end of an episode where `episodic_success`.
    """

    @property
    def control_period(self) -> float:
        """Time between two actions [s]: the session's clock, and a real-time loop's period."""

    @property
    def home_action(self) -> np.ndarray:
        """The action (A,) of the rest pose (basic D-COACH's demonstration starts from it)."""

    @property
    def replayable(self) -> bool:
        """Whether an episode can be rebuilt by replaying its seed and actions (a simulation)."""

    @property
    def episodic_success(self) -> bool:
        """Whether an episode can end in success (info['success'])."""

    def device_report(self) -> dict | None:
        """Figures of the devices behind the environment for the summary (None: simulated)."""


@runtime_checkable
class NamedActions(Protocol):
    """An environment that names its action dimensions (Car Racing: steer, gas, brake)."""

    action_names: tuple[str, ...]
    """One name an action dimension."""


@runtime_checkable
class ObservationChoice(Protocol):
    """An environment's settings that choose what it observes (the arm's: 'image' or 'state');
    an environment without the choice observes images (Car Racing)."""

    obs: str


@runtime_checkable
class SceneChoice(Protocol):
    """An environment's settings that choose a simulated scene (the arm's: 'plain' or
    'cluttered'); an environment without the choice has the plain one."""

    scene: str


def observation_of(env_config: Any) -> str:
    """What an environment of these settings observes (`ObservationChoice`; else 'image')."""
    return env_config.obs if isinstance(env_config, ObservationChoice) else "image"


def scene_of(env_config: Any) -> str:
    """The scene of an environment of these settings (`SceneChoice`; else 'plain')."""
    return env_config.scene if isinstance(env_config, SceneChoice) else "plain"


def action_names(env: gym.Env) -> tuple[str, ...] | None:
    """What each action dimension is called, where the environment says (`NamedActions`), else None."""
    inner = env.unwrapped
    return tuple(str(name) for name in inner.action_names) if isinstance(inner, NamedActions) else None


@runtime_checkable
class ReportsState(Protocol):
    """An environment that gives its low-dimensional state whatever the policy observes (the arm)."""

    def state(self) -> np.ndarray:
        """The state (D,) float32 of the world now."""


@runtime_checkable
class NamedCamera(Protocol):
    """An environment whose image observation comes from a named camera (the arm's: overhead)."""

    camera_name: str


def camera_name(env: gym.Env) -> str:
    """The camera the image observation comes from, where the environment says (`NamedCamera`),
    else 'camera'."""
    inner = env.unwrapped
    return str(inner.camera_name) if isinstance(inner, NamedCamera) else "camera"


def teachable(env: gym.Env) -> TeachableEnv:
    """env.unwrapped as a TeachableEnv; ConfigError if it does not answer the contract."""
    inner = env.unwrapped
    if not isinstance(inner, TeachableEnv):
        missing = [name for name in ("control_period", "home_action", "replayable", "episodic_success",
                                     "device_report") if name not in dir(inner)]
        raise ConfigError(f"{type(inner).__name__} cannot be taught by a session: it lacks {', '.join(missing)} "
                          "(see dcoach.session.contract.TeachableEnv)")
    return inner


__all__ = ["NamedActions", "NamedCamera", "ObservationChoice", "ReportsState", "SceneChoice", "TeachableEnv",
           "action_names", "camera_name", "observation_of", "scene_of", "teachable"]
