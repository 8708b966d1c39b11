"""The base of the arm's tasks: what a task adds to the arm, with the optional parts defaulted."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from dcoach.arm.backend import Backend
from dcoach.arm.model import ArmScene
from dcoach.arm.workspace import Workspace


class ArmTask:
    """A task of the arm: its scene, its objects' behaviour and its oracle.

    A task module defines a subclass with `name`, `scene_file` and `ee_height`, and its own
    `reset` and `teacher_target`; the rest has defaults (no scripted motion, no end but time, no
    extra info, no success). `bind` is called once the scene is loaded, before any reset (on a real
    arm, where the world is not reset, it is the only place a task learns the workspace).
    """

    name: ClassVar[str]
    """Short name, e.g. 'reacher' (checkpoints and summaries carry it)."""
    scene_file: ClassVar[str]
    """MJCF scene in dcoach/arm/assets/ with the mount site, the overhead camera and a body named 'object'."""
    ee_height: ClassVar[float]
    """World z of the end-effector target above the table [m]."""
    episodic_success: ClassVar[bool] = False
    """Whether an episode can end in success (info['success']); summaries then report success rates."""

    workspace: Workspace | None = None

    def bind(self, scene: ArmScene, workspace: Workspace) -> None:
        """The loaded scene (read sizes from its model) and the workspace actions map onto."""
        self.workspace = workspace

    def reset(self, backend: Backend, workspace: Workspace, rng: np.random.Generator) -> None:
        """Place the objects for a new episode (in simulation only)."""
        raise NotImplementedError

    def before_physics(self, backend: Backend, period: float) -> None:
        """Move scripted objects over the coming control period [s] (in simulation only)."""

    def teacher_target(self, backend: Backend) -> np.ndarray:
        """Where the oracle wants the end effector, world x, y (2,) [m]."""
        raise NotImplementedError

    def terminated(self, backend: Backend) -> bool:
        """Whether the episode ended by the task's own rule (not by time)."""
        return False

    def info(self, backend: Backend) -> dict[str, Any]:
        """Task-specific entries for the step's info."""
        return {}


__all__ = ["ArmTask"]
