"""The arm: its MJCF model, the overhead camera, mink IK, the simulation backend and the gymnasium env."""

import os

# Offscreen rendering without a display (EGL on Mesa); must be set before mujoco is imported.
os.environ.setdefault("MUJOCO_GL", "egl")
# Mesa's software rasteriser renders on the calling thread: its worker threads would compete with
# PyTorch's for the cores between frames (measured: a 64x64 reconstruction right after a
# 640x480 render took 3.0 ms with them, 0.8 ms without; small renders are faster too).
os.environ.setdefault("LP_NUM_THREADS", "0")

from dcoach.arm.camera import PinholeCamera
from dcoach.arm.cost import image_distance_cost
from dcoach.arm.env import OBJECT_BODY, OBSERVATIONS, ArmEnv, ArmTask, EnvConfig
from dcoach.arm.ik import ArmIK, IKConfig
from dcoach.arm.image import resize_area
from dcoach.arm.model import ARM_PREFIX, ASSETS_DIR, JOINT_NAMES, ArmScene, load_arm_model, load_scene
from dcoach.arm.paths import SmoothRandomPath
from dcoach.arm.sim import FULL_FRAME, SimBackend
from dcoach.arm.workspace import Workspace

__all__ = [
    "PinholeCamera", "image_distance_cost", "OBJECT_BODY", "OBSERVATIONS", "ArmEnv", "ArmTask", "EnvConfig", "ArmIK",
    "IKConfig", "resize_area", "ARM_PREFIX", "ASSETS_DIR", "JOINT_NAMES", "ArmScene", "load_arm_model",
    "load_scene", "SmoothRandomPath", "FULL_FRAME", "SimBackend", "Workspace",
]
