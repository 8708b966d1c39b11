"""Teaching sessions: the loop of Algorithm 2 with an environment, an agent and a teacher."""

from dcoach.session.cli_config import add_config_options, config_from_args
from dcoach.session.config import SessionConfig
from dcoach.session.loop import (SessionRecord, SessionResult, StepEvent, StepObserver, Teacher, episode_seed,
                                 replay_cost, replay_episodes, run_fixed_policy, run_session)
from dcoach.session.outputs import COSTS_FILE, POLICY_FILE, SUMMARY_FILE, write_costs, write_summary

__all__ = ["add_config_options", "config_from_args", "SessionConfig", "SessionRecord", "SessionResult",
           "StepEvent", "StepObserver", "Teacher", "episode_seed", "replay_cost", "replay_episodes", "run_fixed_policy", "run_session", "COSTS_FILE",
           "POLICY_FILE", "SUMMARY_FILE", "write_costs", "write_summary"]
