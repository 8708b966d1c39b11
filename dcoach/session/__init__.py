"""Teaching sessions: the loop of Algorithm 2 with an environment, an agent and a teacher."""

from dcoach.session.command import TEACHERS, main_for, run_teaching_command
from dcoach.session.config import SessionConfig
from dcoach.session.loop import SessionRecord, SessionResult, Teacher, episode_seed, replay_cost, run_session

__all__ = ["TEACHERS", "main_for", "run_teaching_command", "SessionConfig", "SessionRecord",
           "SessionResult", "Teacher", "episode_seed", "replay_cost", "run_session"]
