"""Duckie Racing, the paper's second benchmark, as a MuJoCo lane-following task: the Duckiebot on a
loop road, its curve gamma, the inverse kinematics of its actions, the environment and its expert."""

from dcoach.duckie.env import ACTION_HIGH, ACTION_LOW, DuckieConfig, DuckieRacingEnv, lane_reward, make_env
from dcoach.duckie.expert import DuckieExpertConfig, LaneControllerGains, expert_action, lane_controller_action
from dcoach.duckie.kinematics import body_speeds, wheel_speeds
from dcoach.duckie.track import LaneCurve, LanePose

__all__ = ["ACTION_HIGH", "ACTION_LOW", "DuckieConfig", "DuckieExpertConfig", "DuckieRacingEnv", "LaneControllerGains",
           "LaneCurve", "LanePose", "body_speeds", "expert_action", "lane_controller_action", "lane_reward",
           "make_env", "wheel_speeds"]
