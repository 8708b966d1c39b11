"""The arm: its MJCF model, the overhead camera, mink IK, the simulation backend and the gymnasium env."""

import dcoach  # noqa: F401  (sets MUJOCO_GL and the other process defaults before mujoco is imported)

from dcoach.arm.camera import PinholeCamera
from dcoach.arm.clutter import SCENES, Clutter, add_clutter
from dcoach.arm.cost import image_distance_cost
from dcoach.arm.backend import Backend
from dcoach.arm.env import OBJECT_BODY, OBSERVATIONS, ArmEnv, EnvConfig
from dcoach.arm.ik import ArmIK, IKConfig
from dcoach.arm.image import resize_area
from dcoach.arm.model import ARM_PREFIX, ASSETS_DIR, JOINT_NAMES, ArmScene, load_arm_model, load_scene
from dcoach.arm.paths import SmoothRandomPath
from dcoach.arm.sim import FULL_FRAME, SimBackend
from dcoach.arm.workspace import Workspace
from dcoach.arm.suite import ArmTask, PusherConfig, PusherTask, ReacherConfig, ReacherTask

__all__ = [
    "Backend", "PusherConfig", "PusherTask", "ReacherConfig", "ReacherTask", "PinholeCamera", "image_distance_cost", "OBJECT_BODY", "OBSERVATIONS", "ArmEnv", "ArmTask", "EnvConfig", "ArmIK",
    "IKConfig", "resize_area", "ARM_PREFIX", "ASSETS_DIR", "JOINT_NAMES", "ArmScene", "load_arm_model",
    "load_scene", "SmoothRandomPath", "FULL_FRAME", "SimBackend", "Workspace", "Clutter", "SCENES", "add_clutter",
]
