"""Reacher: an object moves over the table; the end effector must stay over it.

    python -m tasks.reacher --teacher sim [--variant A|B|C|basic|coach] [--obs image|state] [--minutes M] [--seed S] [--hz HZ] [--out DIR]

The scene is assets/reacher.xml; the environment is registered as `dcoach/Reacher-v0`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from dcoach.arm import OBJECT_BODY, ArmEnv, EnvConfig, SimBackend, SmoothRandomPath, Workspace
from dcoach.errors import ConfigError
from tasks.teach import main_for


@dataclass(frozen=True)
class ReacherConfig:
    """How the reacher's object moves."""

    object_speed: float = 0.03
    """Speed of the object over the table [m/s]."""
    turn_radius: float = 0.03
    """Tightest turn of the object's path [m]."""
    margin: float = 0.9
    """The object stays within this fraction of the workspace's half extents."""

    def __post_init__(self) -> None:
        if self.object_speed < 0:
            raise ConfigError(f"object_speed must be >= 0 m/s, got {self.object_speed}")
        if self.turn_radius <= 0:
            raise ConfigError(f"turn_radius must be > 0 m, got {self.turn_radius}")
        if not 0 < self.margin <= 1:
            raise ConfigError(f"margin must lie in (0, 1], got {self.margin}")


class ReacherTask:
    """The object follows a smooth random path; the oracle's target is the object itself."""

    name = "reacher"
    scene_file = "reacher.xml"
    ee_height = 0.03  # the tip's marker passes 2 cm above the 1 cm disc

    def __init__(self, config: ReacherConfig = ReacherConfig()):
        self.config = config
        self.path: SmoothRandomPath | None = None

    def reset(self, sim: SimBackend, workspace: Workspace, rng: np.random.Generator) -> None:
        reach = workspace.half_extent * self.config.margin
        self.path = SmoothRandomPath(workspace.center - reach, workspace.center + reach,
                                     self.config.object_speed, self.config.turn_radius, rng)
        self._place(sim, self.path.position)

    def _place(self, sim: SimBackend, xy: np.ndarray) -> None:
        mocap = sim.model.body(OBJECT_BODY).mocapid[0]
        sim.data.mocap_pos[mocap, :2] = xy
        sim.forward()

    def before_physics(self, sim: SimBackend, period: float) -> None:
        self._place(sim, self.path.advance(period))

    def teacher_target(self, sim: SimBackend) -> np.ndarray:
        return sim.body_position(OBJECT_BODY)[:2]

    def terminated(self, sim: SimBackend) -> bool:
        return False

    def info(self, sim: SimBackend) -> dict[str, Any]:
        return {}


def make_task(config: ReacherConfig = ReacherConfig()) -> ReacherTask:
    """The task alone (what the emulator runs its world with)."""
    return ReacherTask(config)


def make_env(config: EnvConfig = EnvConfig(), task: ReacherConfig = ReacherConfig(),
             render_mode: str | None = None, backend=None) -> ArmEnv:
    """The reacher environment (what gymnasium.make('dcoach/Reacher-v0') builds).

    backend: see ArmEnv (default: the simulation)."""
    return ArmEnv(ReacherTask(task), config, render_mode=render_mode, backend=backend)


config_class = ReacherConfig
"""The task's configuration dataclass (for scripts that drive every task alike)."""

TEACHING_DEFAULTS: dict = {}
"""The reacher's own option defaults (by destination): none, the dataclasses' are tuned for it."""

main = main_for("reacher", make_env, EnvConfig, ReacherConfig, TEACHING_DEFAULTS)

if __name__ == "__main__":
    main()
