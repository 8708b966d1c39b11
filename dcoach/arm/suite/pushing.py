"""Pusher: a puck rests on the table; the arm must push it out across the bottom edge of the image.

The scene is dcoach/arm/assets/pusher.xml; the environment is registered as `dcoach/Pusher-v0`. An
episode ends with success when the puck's centre crosses the workspace's bottom edge, with failure
when it leaves across another edge, and otherwise after the time limit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from dcoach.arm.backend import Backend
from dcoach.arm.env import ArmEnv, EnvConfig
from dcoach.arm.model import ARM_PREFIX, OBJECT_BODY, ArmScene
from dcoach.arm.suite.base import ArmTask
from dcoach.arm.workspace import Workspace
from dcoach.errors import ConfigError

TIP_GEOM = "ee_marker"
"""The arm's tip sphere, whose radius the expert keeps clear of the puck."""


@dataclass(frozen=True)
class PusherConfig:
    """Where the puck starts and how the scripted expert pushes it."""

    start_low_y: float = 0.0
    """Lowest start of the puck [half heights]. A fraction of the workspace's half height above its
    centre."""
    start_high_y: float = 0.4
    """Highest start of the puck [half heights]. Above 0.4 the end effector could not get behind it
    inside the workspace (the top edge is where actions of +1 reach)."""
    start_x: float = 0.6
    """Widest start of the puck [half widths]. A fraction of the workspace's half width, either side
    of its centre."""
    push_lead: float = 0.02
    """The expert's aim beyond the puck's centre [m]."""
    max_step: float = 0.015
    """The expert's longest step [m]. Its target lies at most this far from the end effector (0.15 m/s
    at 10 Hz)."""

    def __post_init__(self) -> None:
        if not -1 <= self.start_low_y <= self.start_high_y <= 1:
            raise ConfigError("need -1 <= start_low_y <= start_high_y <= 1, got "
                              f"{self.start_low_y}, {self.start_high_y}")
        if not 0 <= self.start_x <= 1:
            raise ConfigError(f"start_x must lie in [0, 1], got {self.start_x}")
        if self.push_lead <= 0 or self.max_step <= 0:
            raise ConfigError(f"push_lead and max_step must be > 0 m, got {self.push_lead}, {self.max_step}")


class PusherTask(ArmTask):
    """The puck starts in the upper part of the workspace; the expert gets behind it and pushes down."""

    name = "pusher"
    scene_file = "pusher.xml"
    episodic_success = True  # info['success'] says whether an episode ended well
    ee_height = 0.017  # the tip sphere's centre: 2 mm over the table, at the puck's mid-height

    def __init__(self, config: PusherConfig = PusherConfig()):
        self.config = config
        self.workspace: Workspace | None = None
        self.puck_radius = self.puck_half_height = self.tip_radius = 0.0

    def bind(self, scene: ArmScene, workspace: Workspace) -> None:
        """The workspace whose bottom edge the puck must cross (on a real arm, reset never runs),
        and the puck's and the tip's sizes, read from the scene's model [m]."""
        self.workspace = workspace
        self.puck_radius, self.puck_half_height = scene.model.geom(OBJECT_BODY).size[:2]
        self.tip_radius = float(scene.model.geom(ARM_PREFIX + TIP_GEOM).size[0])

    def _puck_xy(self, backend: Backend) -> np.ndarray:
        return backend.body_position(OBJECT_BODY)[:2]

    def reset(self, backend: Backend, workspace: Workspace, rng: np.random.Generator) -> None:
        self.workspace = workspace
        config = self.config
        ee = backend.ee_position()[:2]
        for _ in range(1000):  # the puck must not start under the arm at rest
            x = workspace.center[0] + rng.uniform(-1, 1) * config.start_x * workspace.half_extent[0]
            y = workspace.center[1] + rng.uniform(config.start_low_y, config.start_high_y) * workspace.half_extent[1]
            if np.hypot(x - ee[0], y - ee[1]) > self.puck_radius + self.tip_radius + 0.01:
                break
        joint = backend.model.joint(OBJECT_BODY)
        backend.data.qpos[joint.qposadr[0]:joint.qposadr[0] + 7] = [x, y, self.puck_half_height, 1, 0, 0, 0]
        backend.data.qvel[joint.dofadr[0]:joint.dofadr[0] + 6] = 0
        backend.forward()

    def teacher_target(self, backend: Backend) -> np.ndarray:
        """The scripted expert, from the simulator's true state: get behind the puck (above it in
        the image) going round it, align with its centre, then push it toward the bottom edge;
        when the puck slides aside, come round again. Targets lie at most `max_step` from the end
        effector, so the arm moves as a careful operator would."""
        config = self.config
        puck = self._puck_xy(backend)
        ee = backend.ee_position()[:2]
        contact = self.puck_radius + self.tip_radius
        offset = ee - puck
        side = 1.0 if offset[0] >= 0 else -1.0
        behind = offset[1] > 0.7 * contact
        clear_height = puck[1] + contact + 0.012
        if behind and abs(offset[0]) < 0.3 * contact:
            # Push through the puck's centre, steering the contact point to keep it going straight.
            target = np.array([puck[0] - 0.5 * offset[0], puck[1] - config.push_lead])
        elif behind:
            target = np.array([puck[0], clear_height])  # slide over to the puck's centre line
        elif abs(offset[0]) < contact + 0.01:
            target = np.array([puck[0] + side * (contact + 0.02), ee[1]])  # step out sideways first
        else:
            target = np.array([puck[0] + side * (contact + 0.02), clear_height])  # go round it
        step = target - ee
        distance = np.linalg.norm(step)
        if distance > config.max_step:
            target = ee + step * (config.max_step / distance)
        return target

    def _edge(self, backend: Backend) -> str | None:
        """Which workspace edge the puck's centre has crossed: 'bottom', 'other', or None."""
        workspace = self.workspace
        low = workspace.center - workspace.half_extent
        high = workspace.center + workspace.half_extent
        puck = self._puck_xy(backend)
        if puck[1] < low[1]:
            return "bottom"
        if puck[0] < low[0] or puck[0] > high[0] or puck[1] > high[1]:
            return "other"
        return None

    def terminated(self, backend: Backend) -> bool:
        return self._edge(backend) is not None

    def info(self, backend: Backend) -> dict[str, Any]:
        workspace = self.workspace
        top = workspace.center[1] + workspace.half_extent[1]
        progress = (top - self._puck_xy(backend)[1]) / (2 * workspace.half_extent[1])
        return {"progress": float(np.clip(progress, 0.0, 1.0)), "success": self._edge(backend) == "bottom"}


def make_env(config: EnvConfig = EnvConfig(), task: PusherConfig = PusherConfig(),
             render_mode: str | None = None, backend=None) -> ArmEnv:
    """The pusher environment (what gymnasium.make('dcoach/Pusher-v0') builds)."""
    return ArmEnv(PusherTask(task), config, render_mode=render_mode, backend=backend)


make_env.metadata = ArmEnv.metadata  # gymnasium.make reads its render modes off the entry point


__all__ = ["PusherConfig", "PusherTask", "TIP_GEOM", "make_env"]
