"""Car Racing (gymnasium's CarRacing-v3, Box2D) as a task of the testbed: the environment and its expert."""

from dcoach.car.env import ACTION_HIGH, ACTION_LOW, CarRacingConfig, CarRacingEnv, make_env
from dcoach.car.expert import ExpertConfig, TrackGeometry, expert_action

__all__ = ["ACTION_HIGH", "ACTION_LOW", "CarRacingConfig", "CarRacingEnv", "ExpertConfig", "TrackGeometry",
           "expert_action", "make_env"]
