"""mink differential IK: a Cartesian end-effector target -> joint targets, within limits."""

from __future__ import annotations

from dataclasses import dataclass

import mink
import mujoco
import numpy as np

from dcoach.arm.model import EE_SITE, JOINT_NAMES
from dcoach.errors import ConfigError


@dataclass(frozen=True)
class IKConfig:
    """Settings of the differential IK solved once per control step."""

    iterations: int = 3
    """IK iterations per control step; each integrates over period / iterations."""
    posture_cost: float = 1e-3
    """Weight of the pull toward the home posture (resolves the elbow's redundancy; 1e-2 leaves ~1 mm error)."""
    damping: float = 1e-3
    """Levenberg-Marquardt damping of the IK least squares."""
    max_joint_speed: float = 4.0
    """Joint velocity limit [rad/s]: a hobby servo's top speed is 5-6 rad/s."""
    limit_margin: float = 0.05
    """Joint targets stay this far inside the joint limits [rad]."""
    solver: str = "daqp"
    """QP solver (the one that comes with mink)."""

    def __post_init__(self) -> None:
        if self.iterations < 1:
            raise ConfigError(f"IK iterations must be >= 1, got {self.iterations}")
        if self.max_joint_speed <= 0:
            raise ConfigError(f"IK max_joint_speed must be > 0 rad/s, got {self.max_joint_speed}")


class ArmIK:
    """Turns end-effector targets in the arm base's frame into joint targets for the arm model."""

    def __init__(self, arm_model: mujoco.MjModel, home_q: np.ndarray, config: IKConfig = IKConfig()):
        self.config = config
        self.configuration = mink.Configuration(arm_model)
        self.ee_task = mink.FrameTask(frame_name=EE_SITE, frame_type="site", position_cost=1.0,
                                      orientation_cost=0.0)
        self.posture_task = mink.PostureTask(arm_model, cost=config.posture_cost)
        self.posture_task.set_target(np.asarray(home_q, dtype=np.float64))
        self.limits = [
            mink.ConfigurationLimit(arm_model, min_distance_from_limits=config.limit_margin),
            mink.VelocityLimit(arm_model, {name: config.max_joint_speed for name in JOINT_NAMES}),
        ]
        self.reset(home_q)

    def reset(self, q: np.ndarray) -> None:
        """Start from joint angles q (3,) [rad], e.g. the measured ones at an episode's start."""
        self.configuration.update(np.asarray(q, dtype=np.float64).copy())

    @property
    def q(self) -> np.ndarray:
        """The current joint targets (3,) [rad]."""
        return self.configuration.q.copy()

    def solve(self, target: np.ndarray, period: float) -> np.ndarray:
        """Move the joint targets toward putting the end effector at `target` (3,) [m, base frame].

        `period` is the control period [s]: joint motion is limited to max_joint_speed * period.
        Returns the new joint targets (3,) [rad]. An unreachable target stretches the arm toward it.
        """
        self.ee_task.set_target(mink.SE3.from_translation(np.asarray(target, dtype=np.float64)))
        dt = period / self.config.iterations
        tasks = [self.ee_task, self.posture_task]
        for _ in range(self.config.iterations):
            velocity = mink.solve_ik(self.configuration, tasks, dt, self.config.solver,
                                     damping=self.config.damping, limits=self.limits)
            self.configuration.integrate_inplace(velocity, dt)
        return self.q
