"""The arm's MJCF model and the scenes composed from it with MjSpec.

The arm is defined once in assets/arm3dof.xml; a scene file (table, objects, the overhead camera
and a site named "arm_mount") gets the arm attached at that site, its names prefixed "arm/".
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from dcoach.errors import ConfigError

ASSETS_DIR = Path(__file__).resolve().parent / "assets"
"""Where the MJCF files and the example calibration live (package data of dcoach.arm)."""
ARM_FILE = ASSETS_DIR / "arm3dof.xml"
ARM_PREFIX = "arm/"
"""Prefix of the arm's element names inside a scene."""
JOINT_NAMES = ("base_yaw", "shoulder", "elbow")
"""The arm's joints (and their position actuators), base to tip."""
EE_SITE = "ee"
"""The end-effector site, at the centre of the tip's marker sphere."""
MOUNT_SITE = "arm_mount"
"""The site of a scene where the arm is attached (with MjSpec here, or with dm_control's PyMJCF)."""
CAMERA_NAME = "overhead"
OBJECT_BODY = "object"
"""The task's object (the reacher's disc, the pusher's puck) in every scene."""
WORKSPACE_GEOM = "workspace"
"""A flat box geom on the table whose extent defines the reachable workspace."""


@dataclass(frozen=True)
class ArmScene:
    """A compiled scene with the arm attached, plus the arm alone for IK."""

    model: mujoco.MjModel
    """The whole scene; the arm's names carry ARM_PREFIX."""
    arm_model: mujoco.MjModel
    """The arm on its own, base at its origin: what IK works in."""
    mount_position: np.ndarray
    """(3,) the arm base's origin in the world frame [m]."""
    mount_rotation: np.ndarray
    """(3, 3) the arm base's orientation in the world frame (columns: base axes)."""
    home_q: np.ndarray
    """(3,) joint angles of the arm's `home` keyframe [rad]."""

    def world_to_arm(self, point: np.ndarray) -> np.ndarray:
        """A world point (3,) [m] expressed in the arm base's frame."""
        return self.mount_rotation.T @ (np.asarray(point, dtype=np.float64) - self.mount_position)

    def arm_to_world(self, point: np.ndarray) -> np.ndarray:
        """A point (3,) in the arm base's frame expressed in the world frame [m]."""
        return self.mount_rotation @ np.asarray(point, dtype=np.float64) + self.mount_position


def load_arm_model() -> mujoco.MjModel:
    """The arm alone, compiled from assets/arm3dof.xml."""
    return mujoco.MjModel.from_xml_path(str(ARM_FILE))


def load_scene(scene_file: str | Path, edit: Callable[[mujoco.MjSpec], None] | None = None) -> ArmScene:
    """Compile `scene_file` (a path, or a name in ASSETS_DIR) with the arm attached at its mount site.

    edit(spec), if given, changes the scene's spec before the arm is attached (its names are the
    scene's own, unprefixed): how a variant of a scene adds elements without a file of its own
    (dcoach.arm.clutter.add_clutter).
    """
    path = Path(scene_file)
    if not path.is_absolute() and not path.exists():
        path = ASSETS_DIR / path
    if not path.is_file():
        raise ConfigError(f"scene file {scene_file} not found (looked in {ASSETS_DIR})")
    scene_spec = mujoco.MjSpec.from_file(str(path))
    if edit is not None:
        edit(scene_spec)
    arm_spec = mujoco.MjSpec.from_file(str(ARM_FILE))
    mount = scene_spec.site(MOUNT_SITE)
    if mount is None:
        raise ConfigError(f"scene {path.name} has no site named {MOUNT_SITE!r} to attach the arm to")
    scene_spec.attach(arm_spec, prefix=ARM_PREFIX, site=mount)
    model = scene_spec.compile()

    arm_model = load_arm_model()
    home_q = arm_model.key("home").qpos.copy()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    base = data.body(ARM_PREFIX + "base")
    return ArmScene(model=model, arm_model=arm_model, mount_position=base.xpos.copy(),
                    mount_rotation=base.xmat.reshape(3, 3).copy(), home_q=home_q)
