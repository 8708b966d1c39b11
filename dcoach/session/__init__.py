"""Teaching sessions: the loop of Algorithm 2 with an environment, an agent and a teacher."""

from dcoach.session.cli_config import add_config_options, config_from_args
from dcoach.session.config import SessionConfig
from dcoach.session.controls import Command, Controls, LoopStatus
from dcoach.session.contract import TeachableEnv, teachable
from dcoach.session.episodes import SessionEpisodes
from dcoach.session.loop import SessionResult, StepEvent, StepObserver, Teacher, TeachingSession, run_session
from dcoach.stop_signals import on_stop_signals, stop_on_signals
from dcoach.session.outputs import (COSTS_FILE, POLICY_FILE, REWARDS_FILE, SUMMARY_FILE, steps_file, write_costs,
                                    write_rewards, write_steps, write_summary)
from dcoach.session.record import SessionRecord, episode_seed
from dcoach.session.held_out import held_out_performance, held_out_returns
from dcoach.session.replays import replay_cost, replay_episodes, run_fixed_policy
from dcoach.session.store import CorrectionLog, SessionStore

__all__ = ["TeachableEnv", "teachable", "SessionEpisodes", "add_config_options", "config_from_args", "SessionConfig", "Command", "Controls", "LoopStatus",
           "SessionResult", "StepEvent", "StepObserver", "Teacher", "TeachingSession", "run_session",
           "on_stop_signals", "stop_on_signals", "COSTS_FILE", "POLICY_FILE", "SUMMARY_FILE", "write_costs", "write_summary",
           "REWARDS_FILE", "steps_file", "write_rewards", "write_steps", "held_out_returns",
           "SessionRecord", "episode_seed", "held_out_performance", "replay_cost", "replay_episodes", "run_fixed_policy",
           "CorrectionLog", "SessionStore"]
