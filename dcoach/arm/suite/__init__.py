"""The arm's tasks: each one module with its configuration, its task class and its env factory."""

from dcoach.arm.suite.base import ArmTask
from dcoach.arm.suite.pushing import PusherConfig, PusherTask
from dcoach.arm.suite.reaching import ReacherConfig, ReacherTask

__all__ = ["ArmTask", "PusherConfig", "PusherTask", "ReacherConfig", "ReacherTask"]
