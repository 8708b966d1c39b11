"""Pusher: a puck rests on the table; the arm must push it out across the bottom edge of the image.

    python -m tasks.pusher --teacher sim [--variant A|B|C|basic|coach] [--obs image|state] [--minutes M] [--seed S] [--hz HZ] [--out DIR]

The scene is assets/pusher.xml; the environment is registered as `dcoach/Pusher-v0`. An episode
ends with success when the puck's centre crosses the workspace's bottom edge, with failure when it
leaves across another edge, and otherwise after the time limit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from dcoach.arm import OBJECT_BODY, ArmEnv, EnvConfig, SimBackend, Workspace
from dcoach.errors import ConfigError
from tasks.teach import main_for

PUCK_RADIUS = 0.025   # [m], as in assets/pusher.xml
TIP_RADIUS = 0.015    # [m], the end-effector marker sphere
PUCK_HALF_HEIGHT = 0.015


@dataclass(frozen=True)
class PusherConfig:
    """Where the puck starts and how the scripted expert pushes it."""

    start_low_y: float = 0.0
    """Lowest start of the puck, as a fraction of the workspace's half height above its centre."""
    start_high_y: float = 0.4
    """Highest start of the puck, same units: above 0.4 the end effector could not get behind it
    inside the workspace (the top edge is where actions of +1 reach)."""
    start_x: float = 0.6
    """The puck starts within this fraction of the workspace's half width of its centre."""
    push_lead: float = 0.02
    """The expert aims this far beyond the puck's centre while pushing [m]."""
    max_step: float = 0.015
    """The expert's target lies at most this far from the end effector [m] (0.15 m/s at 10 Hz)."""

    def __post_init__(self) -> None:
        if not -1 <= self.start_low_y <= self.start_high_y <= 1:
            raise ConfigError("need -1 <= start_low_y <= start_high_y <= 1, got "
                              f"{self.start_low_y}, {self.start_high_y}")
        if not 0 <= self.start_x <= 1:
            raise ConfigError(f"start_x must lie in [0, 1], got {self.start_x}")
        if self.push_lead <= 0 or self.max_step <= 0:
            raise ConfigError(f"push_lead and max_step must be > 0 m, got {self.push_lead}, {self.max_step}")


class PusherTask:
    """The puck starts in the upper part of the workspace; the expert gets behind it and pushes down."""

    name = "pusher"
    scene_file = "pusher.xml"
    episodic_success = True  # info['success'] says whether an episode ended well
    ee_height = 0.017  # the tip sphere's centre: 2 mm over the table, at the puck's mid-height

    def __init__(self, config: PusherConfig = PusherConfig()):
        self.config = config
        self.workspace: Workspace | None = None

    def bind(self, workspace: Workspace) -> None:
        """The workspace whose bottom edge the puck must cross (on a real arm, reset never runs)."""
        self.workspace = workspace

    def _puck_xy(self, sim: SimBackend) -> np.ndarray:
        return sim.body_position(OBJECT_BODY)[:2]

    def reset(self, sim: SimBackend, workspace: Workspace, rng: np.random.Generator) -> None:
        self.workspace = workspace
        config = self.config
        ee = sim.ee_position()[:2]
        for _ in range(1000):  # the puck must not start under the arm at rest
            x = workspace.center[0] + rng.uniform(-1, 1) * config.start_x * workspace.half_extent[0]
            y = workspace.center[1] + rng.uniform(config.start_low_y, config.start_high_y) * workspace.half_extent[1]
            if np.hypot(x - ee[0], y - ee[1]) > PUCK_RADIUS + TIP_RADIUS + 0.01:
                break
        joint = sim.model.joint(OBJECT_BODY)
        sim.data.qpos[joint.qposadr[0]:joint.qposadr[0] + 7] = [x, y, PUCK_HALF_HEIGHT, 1, 0, 0, 0]
        sim.data.qvel[joint.dofadr[0]:joint.dofadr[0] + 6] = 0
        sim.forward()

    def before_physics(self, sim: SimBackend, period: float) -> None:
        pass

    def teacher_target(self, sim: SimBackend) -> np.ndarray:
        """The scripted expert, from the simulator's true state: get behind the puck (above it in
        the image) going round it, align with its centre, then push it toward the bottom edge;
        when the puck slides aside, come round again. Targets lie at most `max_step` from the end
        effector, so the arm moves as a careful operator would."""
        config = self.config
        puck = self._puck_xy(sim)
        ee = sim.ee_position()[:2]
        contact = PUCK_RADIUS + TIP_RADIUS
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

    def _edge(self, sim: SimBackend) -> str | None:
        """Which workspace edge the puck's centre has crossed: 'bottom', 'other', or None."""
        workspace = self.workspace
        low = workspace.center - workspace.half_extent
        high = workspace.center + workspace.half_extent
        puck = self._puck_xy(sim)
        if puck[1] < low[1]:
            return "bottom"
        if puck[0] < low[0] or puck[0] > high[0] or puck[1] > high[1]:
            return "other"
        return None

    def terminated(self, sim: SimBackend) -> bool:
        return self._edge(sim) is not None

    def info(self, sim: SimBackend) -> dict[str, Any]:
        workspace = self.workspace
        top = workspace.center[1] + workspace.half_extent[1]
        progress = (top - self._puck_xy(sim)[1]) / (2 * workspace.half_extent[1])
        return {"progress": float(np.clip(progress, 0.0, 1.0)), "success": self._edge(sim) == "bottom"}


def make_task(config: PusherConfig = PusherConfig()) -> PusherTask:
    """The task alone (what the emulator runs its world with)."""
    return PusherTask(config)


def make_env(config: EnvConfig = EnvConfig(), task: PusherConfig = PusherConfig(),
             render_mode: str | None = None, backend=None) -> ArmEnv:
    """The pusher environment (what gymnasium.make('dcoach/Pusher-v0') builds).

    backend: see ArmEnv (default: the simulation)."""
    return ArmEnv(PusherTask(task), config, render_mode=render_mode, backend=backend)


config_class = PusherConfig
"""The task's configuration dataclass (for scripts that drive every task alike)."""

TEACHING_DEFAULTS = {"AgentConfig.error_magnitude": 0.1, "AgentConfig.learning_rate": 1.5e-3,
                     "AgentConfig.learning_rate_hold": 0.0, "AgentConfig.learning_rate_half_life": 2000.0,
                     "AgentConfig.learning_rate_floor": 1e-4, "AgentConfig.replay_interval": 10,
                     "NetworkConfig.centred_input": False}
"""The pusher's own option defaults (by destination): e = 0.1 (the expert's targets lie within
1.5 cm of the tip), the learning rate halving every 2000 steps from step 0, pixels in [0, 1] and
the paper's b = 10. Each was measured against the reacher's value: docs/hyperparameters.md."""

main = main_for("pusher", make_env, EnvConfig, PusherConfig, TEACHING_DEFAULTS)

if __name__ == "__main__":
    main()
