"""What the arm's environment needs of a backend: the MuJoCo simulation or the real arm."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import mujoco
import numpy as np

from dcoach.arm.camera import PinholeCamera
from dcoach.pacing import Pacer


@runtime_checkable
class Backend(Protocol):
    """The joints, the world and the overhead camera of one arm scene.

    `SimBackend` simulates them; `RealBackend` drives servos, reads a camera and finds the marker
    and the object in its frames. The environment, the tasks and the viewers use only this.
    """

    simulated: bool
    """Whether the world is simulated: tasks then place and move its objects, and episodes can be replayed."""
    model: mujoco.MjModel
    """The scene's model (on a real arm, a mirror of it posed with the measured joints)."""
    data: mujoco.MjData
    camera: PinholeCamera
    """The overhead camera's model, at the full frame's size."""

    @property
    def paces_itself(self) -> bool:
        """Whether `advance` waits for real time to pass (the real arm); see dcoach.pacing.SelfPaced."""

    @property
    def pacer(self) -> Pacer | None:
        """The pacer `advance` waits on (None in simulation, and before the first step)."""

    def reset(self, q: np.ndarray) -> None:
        """Bring the arm to joint angles q (3,) [rad] (in simulation, the whole scene to its start)."""

    def joint_positions(self) -> np.ndarray:
        """Measured joint angles (3,) [rad]."""

    def command(self, q: np.ndarray) -> None:
        """Set the joint targets (3,) [rad]."""

    def advance(self, duration: float) -> None:
        """Let `duration` [s] pass (simulated, or waited for in real time), then sense the world."""

    def sense(self) -> None:
        """Read the world anew without letting time pass (the simulation is always current)."""

    def forward(self) -> None:
        """Recompute positions after the state was set by hand (a no-op on a real arm)."""

    def ee_position(self) -> np.ndarray:
        """The end effector's world position (3,) [m]."""

    def body_position(self, name: str) -> np.ndarray:
        """A scene body's world position (3,) [m] (on a real arm only the object's, as seen)."""

    def ee_px(self) -> np.ndarray:
        """Where the end effector appears in the full frame (2,) [px]."""

    def object_px(self) -> np.ndarray:
        """Where the object appears in the full frame (2,) [px]."""

    def observation(self, height: int, width: int) -> np.ndarray:
        """The policy's view of the whole camera field, uint8 (height, width, 3)."""

    def full_frame(self) -> np.ndarray:
        """The overhead camera's full frame, uint8 (480, 640, 3) in simulation."""

    def report(self) -> dict | None:
        """Device figures for the session's summary (bus faults, I/O times); None in simulation."""

    def close(self) -> None: ...


__all__ = ["Backend"]
