"""The arm's tasks: each one module with its configuration, its task class and its env factory."""

from dcoach.arm.tasks.base import ArmTask
from dcoach.arm.tasks.pusher import PusherConfig, PusherTask
from dcoach.arm.tasks.reacher import ReacherConfig, ReacherTask

__all__ = ["ArmTask", "PusherConfig", "PusherTask", "ReacherConfig", "ReacherTask"]
