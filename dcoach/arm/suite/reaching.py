"""Reacher: an object moves over the table; the end effector must stay over it.

The scene is dcoach/arm/assets/reacher.xml; the environment is registered as `dcoach/Reacher-v0`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dcoach.arm.backend import Backend
from dcoach.arm.env import ArmEnv, EnvConfig
from dcoach.arm.model import OBJECT_BODY
from dcoach.arm.paths import SmoothRandomPath
from dcoach.arm.suite.base import ArmTask
from dcoach.arm.workspace import Workspace
from dcoach.errors import ConfigError


@dataclass(frozen=True)
class ReacherConfig:
    """How the reacher's object moves."""

    object_speed: float = 0.03
    """Speed of the object over the table [m/s]."""
    turn_radius: float = 0.03
    """Tightest turn of the object's path [m]."""
    margin: float = 0.9
    """Share of the workspace the object stays in. A fraction of the workspace's half extents."""

    def __post_init__(self) -> None:
        if self.object_speed < 0:
            raise ConfigError(f"object_speed must be >= 0 m/s, got {self.object_speed}")
        if self.turn_radius <= 0:
            raise ConfigError(f"turn_radius must be > 0 m, got {self.turn_radius}")
        if not 0 < self.margin <= 1:
            raise ConfigError(f"margin must lie in (0, 1], got {self.margin}")


class ReacherTask(ArmTask):
    """The object follows a smooth random path; the oracle's target is the object itself."""

    name = "reacher"
    scene_file = "reacher.xml"
    ee_height = 0.03  # the tip's marker passes 2 cm above the 1 cm disc

    def __init__(self, config: ReacherConfig = ReacherConfig()):
        self.config = config
        self.path: SmoothRandomPath | None = None

    def reset(self, backend: Backend, workspace: Workspace, rng: np.random.Generator) -> None:
        reach = workspace.half_extent * self.config.margin
        self.path = SmoothRandomPath(workspace.center - reach, workspace.center + reach,
                                     self.config.object_speed, self.config.turn_radius, rng)
        self._place(backend, self.path.position)

    def _place(self, backend: Backend, xy: np.ndarray) -> None:
        mocap = backend.model.body(OBJECT_BODY).mocapid[0]
        backend.data.mocap_pos[mocap, :2] = xy
        backend.forward()

    def before_physics(self, backend: Backend, period: float) -> None:
        self._place(backend, self.path.advance(period))

    def teacher_target(self, backend: Backend) -> np.ndarray:
        return backend.body_position(OBJECT_BODY)[:2]


def make_env(config: EnvConfig = EnvConfig(), task: ReacherConfig = ReacherConfig(),
             render_mode: str | None = None, backend=None) -> ArmEnv:
    """The reacher environment (what gymnasium.make('dcoach/Reacher-v0') builds).

    backend: see ArmEnv (default: the simulation)."""
    return ArmEnv(ReacherTask(task), config, render_mode=render_mode, backend=backend)


make_env.metadata = ArmEnv.metadata  # gymnasium.make reads its render modes off the entry point


__all__ = ["ReacherConfig", "ReacherTask", "make_env"]
