"""The session loop's commands, pacing and saves, on the fake image env (no MuJoCo)."""

import time

import numpy as np
import pytest

from dcoach import AgentConfig, DCoachAgent, SimulatedTeacher, TeacherConfig
from dcoach.session import Command, SessionConfig, TeachingSession, run_session
from fake_env import SquareEnv


class ScriptedControls:
    """Gives `script[i]` at the i-th poll and records what it was shown."""

    def __init__(self, script: dict[int, list[Command]]):
        self.script = script
        self.polls = 0
        self.statuses = []

    def poll(self):
        commands = self.script.get(self.polls, [])
        self.polls += 1
        return commands

    def show(self, status):
        self.statuses.append(status)


class SlowTeacher(SimulatedTeacher):
    """A simulated teacher that takes `delay` seconds on the steps listed."""

    def __init__(self, slow_steps, delay):
        super().__init__(TeacherConfig(alpha=1.0, tau=0.0), np.random.default_rng(0))
        self.slow_steps, self.delay, self.calls = set(slow_steps), delay, 0

    def feedback(self, agent_action, teacher_action, step):
        if self.calls in self.slow_steps:
            time.sleep(self.delay)
        self.calls += 1
        return super().feedback(agent_action, teacher_action, step)


def make_session(teacher=None) -> TeachingSession:
    env = SquareEnv()
    agent = DCoachAgent(env.observation_space.shape, 2, AgentConfig(), seed=0)
    teacher = teacher or SimulatedTeacher(TeacherConfig(alpha=1.0, tau=0.0), np.random.default_rng(0))
    return TeachingSession(env, agent, teacher, seed=0)


def test_commands_pause_reset_test_save_and_quit():
    session = make_session()
    saves = []
    script = {0: [Command.PAUSE], 3: [Command.PAUSE], 5: [Command.RESET], 7: [Command.LEARNING],
              10: [Command.LEARNING], 12: [Command.SAVE], 15: [Command.QUIT]}
    controls = ScriptedControls(script)
    result = run_session(session, SessionConfig(minutes=1.0), controls=controls,
                         save=lambda s, final: saves.append((s.steps, final)))
    # polls 0-2 paused: no steps; then one step per poll from poll 3 on, until the quit at poll 15.
    assert result.steps == 12 and result.stopped_by == "teacher" and result.interrupted
    assert [status.paused for status in controls.statuses[:4]] == [True, True, True, False]
    assert result.record.episode_ends[0][:1] == (0,) and result.record.episode[2] == 1  # reset after 2 steps
    assert result.record.corrected[:4] == [True] * 4
    assert result.record.corrected[4:7] == [False] * 3  # learning off: nothing asked, nothing learnt
    assert session.agent.step == 9
    assert saves == [(9, False), (12, True)]  # the save key, then the exit
    assert "saved at" in controls.statuses[12].message


def test_a_paced_session_holds_the_control_period_and_reports_overruns(capsys):
    session = make_session(SlowTeacher(slow_steps=[4], delay=0.2))
    config = SessionConfig(minutes=1.0 / 60)  # 10 steps at 10 Hz: 1 s
    start = time.perf_counter()
    result = run_session(session, config, pace=True)
    wall = time.perf_counter() - start
    assert result.steps == 10
    assert wall > 0.95  # held to the period (no upper bound: a busy machine may overrun other steps too)
    overruns = dict(result.record.overruns)
    assert 4 in overruns and overruns[4] >= 0.2
    assert result.pacing["steps"] == 10 and result.pacing["overruns"] == len(overruns)
    assert result.pacing["behind_s"] >= 0.1 and result.pacing["realtime_factor"] < 1.0
    assert "falling behind real time" in capsys.readouterr().err


class SelfPacedSquareEnv(SquareEnv):
    """A SquareEnv whose steps wait for the control period themselves, as the real arm's do."""

    paces_itself = True

    def __init__(self):
        super().__init__()
        self.pacer = None
        self.slow_steps = {3}
        self.steps = 0

    def step(self, action):
        from dcoach.pacing import Pacer
        if self.steps in self.slow_steps:
            time.sleep(0.25)
        self.steps += 1
        self.pacer = self.pacer or Pacer(0.1)
        self.pacer.wait()
        return super().step(action)


def test_an_environment_that_paces_itself_is_not_paced_again_and_its_overruns_are_kept(capsys):
    env = SelfPacedSquareEnv()
    agent = DCoachAgent(env.observation_space.shape, 2, AgentConfig(), seed=0)
    session = TeachingSession(env, agent, SimulatedTeacher(TeacherConfig(), np.random.default_rng(0)), seed=0)
    result = run_session(session, SessionConfig(minutes=1.0 / 60), pace=True)
    assert result.steps == 10
    assert result.pacing["steps"] == env.pacer.steps == 10  # one pacer: the environment's
    assert 3 in dict(result.record.overruns) and result.pacing["overruns"] == len(result.record.overruns)
    assert "falling behind real time" in capsys.readouterr().err


def test_an_unpaced_session_runs_as_fast_as_it_can(monkeypatch):
    """Without pacing nothing waits for the clock: no pacer runs and nothing sleeps (by what the
    loop does, not by a wall time that a busy machine can stretch)."""
    slept = []
    monkeypatch.setattr(time, "sleep", lambda seconds: slept.append(seconds))
    session = make_session()
    result = run_session(session, SessionConfig(minutes=0.5))  # 300 steps, 30 s of teacher time
    assert result.steps == 300 and result.pacing is None and not slept


def test_an_exception_still_saves_and_is_not_hidden():
    session = make_session()
    saves = []

    def broken_observer_step(event):
        if event.step == 5:
            raise RuntimeError("viewer crashed")

    observer = type("Broken", (), {"on_step": staticmethod(broken_observer_step)})()
    with pytest.raises(RuntimeError, match="viewer crashed"):
        run_session(session, SessionConfig(minutes=1.0), observers=[observer], save=lambda s, final: saves.append((s.steps, final)))
    assert saves == [(6, True)]


def test_a_resumed_session_runs_only_the_rest_of_its_minutes():
    first = make_session()
    run_session(first, SessionConfig(minutes=0.05))
    state = first.state_dict()
    second = make_session()
    second.load_state_dict(state)
    result = run_session(second, SessionConfig(minutes=0.1))
    assert result.steps == 60 and second.agent.step == 60
