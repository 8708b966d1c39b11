"""Runnable tasks and scripts (python -m tasks.X). Importing this package registers the envs."""

import dcoach  # noqa: F401  (first: the process defaults of dcoach.runtime, before torch and mujoco load)
import gymnasium as gym

gym.register(id="dcoach/Reacher-v0", entry_point="tasks.reacher:make_env")
gym.register(id="dcoach/Pusher-v0", entry_point="tasks.pusher:make_env")
