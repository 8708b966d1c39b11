"""Runnable tasks and scripts (python -m tasks.X). Importing this package registers the envs."""

import gymnasium as gym

gym.register(id="dcoach/Reacher-v0", entry_point="tasks.reacher:make_env")
gym.register(id="dcoach/Pusher-v0", entry_point="tasks.pusher:make_env")
