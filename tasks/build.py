"""A teaching session's running parts, built from its plan, each resource a context manager on
the caller's ExitStack (the environment with its devices, the keyboard, the recorder)."""

from __future__ import annotations

import contextlib
import copy
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import torch

from dcoach.agent import PretrainStats
from dcoach.errors import ConfigError, DCoachError, DeviceError, SaveError
from dcoach.learners import Agent, make_agent
from dcoach.session import (CorrectionLog, SessionRecord, SessionResult, SessionStore, StepObserver,
                            TeachingSession)
from dcoach.session.background import BackgroundWriter
from dcoach.session.contract import teachable
from dcoach.session.frames import FrameLog, FrameRecording
from dcoach.session.keys import KeyboardTeacher
from dcoach.session.loop import Teacher
from dcoach.policy_teacher import PolicyOracle, load_teacher_policy
from dcoach.provenance import code_version
from dcoach.teachers import SimulatedTeacher
from dcoach.viz import open_front_end, open_recorder
from dcoach.session.summary import return_figures, summarise
from dcoach.registry import task_spec
from dcoach.session.settings import SessionSettings
from tasks.session_plan import SessionPlan
from tasks.session_end import pretraining_line, write_outputs

if TYPE_CHECKING:
    from dcoach.viz.recorder import SessionRecorder


@dataclass
class SessionParts:
    """What a teaching command runs."""

    session: TeachingSession
    store: SessionStore | None
    """The session folder (--session or --resume), saved throughout."""
    save: SessionSaver | None
    """Saves the session to `store` (None without a folder)."""
    observers: list[StepObserver]
    human: KeyboardTeacher | None
    """The teacher when a person teaches: the session then shows them the steps and is paced."""
    interaction: contextlib.ExitStack = field(default_factory=contextlib.ExitStack)
    """The resources a person interacts with (the keyboard's window or terminal): closed right after
    the session's loop, before the summary is printed; the caller's stack closes them otherwise."""
    recorder: "SessionRecorder | None" = None
    """The rerun recorder (--rerun), entered on the caller's stack."""


def make_teacher(plan: SessionPlan, env) -> Teacher:
    """The simulated teacher, or a person at the keyboard (a window or the terminal)."""
    settings = plan.settings
    if plan.teacher.simulated:  # the expert, or a policy as its oracle (PolicyOracle on the env)
        settings.teacher.check_action_size(env.action_space.shape[0])
        return SimulatedTeacher(settings.teacher, np.random.default_rng(settings.teacher_seed),
                                period=teachable(env).control_period)
    key_map = plan.key_map
    if key_map.action_size != env.action_space.shape[0]:
        raise ConfigError(f"the key map corrects {key_map.action_size} action dimensions; this task has "
                          f"{env.action_space.shape[0]}")
    return KeyboardTeacher(key_map, open_front_end(plan.request.keyboard, env.unwrapped, key_map))


class SessionSaver:
    """save(session, final) for run_session: a snapshot of the session is taken at once; its files
    (state, new corrections, the frames of a world that cannot be rewound, basic D-COACH's
    demonstration, summary, costs, policy) are written in the background, or before returning when
    final. The first write that fails is kept as a SaveError (`failure`) naming what failed, the
    last good save and how to continue; every later call raises it, and nothing more is written.
    Corrections and frames whose state was not committed are given back to their logs, so each is
    written once whatever fails when."""

    def __init__(self, store: SessionStore, log: CorrectionLog, task_name: str, settings: SessionSettings,
                 teacher: str = "sim", frames: FrameLog | None = None):
        self.store, self.log, self.task_name, self.settings = store, log, task_name, settings
        self.frames = frames
        """The steps' frames to keep in the folder (None: the session's world is replayed instead)."""
        self.teacher = teacher
        """--teacher, for the command that continues the session."""
        self.metric = task_spec(task_name).metric
        self.writer = BackgroundWriter()
        self.saved: tuple[int, float] | None = None
        """(steps, simulated seconds) of the last state committed by this run."""
        self._failure: SaveError | None = None

    def failure(self) -> SaveError | None:
        """The first save that failed, as the error that stops the session (None: none has)."""
        return self._failure

    def last_good(self) -> str:
        """Where the folder stands: the last state committed, by this run or an earlier one."""
        if self.saved is not None:
            steps, seconds = self.saved
            return f"the last good save is at {seconds / 60:.2f} simulated minutes ({steps} steps)"
        if (self.store.directory / "state.pt").is_file():
            return "the last good save is the one this session was resumed from"
        return "nothing was saved yet"

    def _failed(self, error: BaseException) -> None:
        directory, config = self.store.directory, self.settings.session
        what = (f"{str(error.filename).removesuffix('.tmp')}: {error.strerror}"
                if isinstance(error, OSError) and error.filename and error.strerror else f"{type(error).__name__}: {error}")
        self._failure = SaveError(
            f"saving the session in {directory} failed ({what}); {self.last_good()}; free space or make the "
            f"folder writable, then continue with: python -m tasks.{self.task_name} --teacher {self.teacher} "
            f"--resume {directory} --minutes {config.minutes:g}")

    def __call__(self, session: TeachingSession, final: bool) -> None:
        self.writer.wait()  # the previous write may fail now: then nothing more is written
        if self._failure is not None:
            raise self._failure
        settings, store, log = self.settings, self.store, self.log
        state = session.state_dict()  # a deep copy: the loop may go on while it is written
        corrections = log.take()
        frames = self.frames.take() if self.frames is not None else None
        # the store writes the demonstration only if its folder has none yet, so handing it on every save is cheap
        demonstration = session.pretrained_on
        record = SessionRecord.from_state(session.record.state_dict())
        network = copy.deepcopy(session.agent.policy)
        result = SessionResult(record=record, wall_seconds=session.wall_seconds)
        running = summarise(self.task_name, session.agent, settings.session, session.period, result, None, None,
                            preset=settings.preset, settings=settings.resolved(), metric=self.metric,
                            returns=return_figures(session.env, settings.session, record, references=False)
                            if self.metric == "return" else None)
        saved = (session.steps, session.steps * session.period)

        def write() -> None:
            committed, committed_frames = store.log_chunks, store.frame_chunks
            try:
                store.save(state, corrections, demonstration, frames)
            except BaseException:
                if store.log_chunks == committed:  # not part of the saved session: the next state takes them
                    log.give_back(corrections)
                if self.frames is not None and store.frame_chunks == committed_frames:
                    self.frames.give_back(frames)
                raise
            self.saved = saved
            write_outputs(store.directory, running, record, network)

        self.writer.submit(write, on_error=self._failed)
        if final:
            self.writer.wait()
            if self._failure is not None:
                raise self._failure


def session_saver(store: SessionStore, log: CorrectionLog, task_name: str, settings: SessionSettings,
                  teacher: str = "sim", frames: FrameLog | None = None) -> SessionSaver:
    """The saver of a session kept in `store` (see SessionSaver)."""
    return SessionSaver(store, log, task_name, settings, teacher, frames)


def build_session(plan: SessionPlan, resources: contextlib.ExitStack) -> SessionParts:
    """The session of `plan`, its folder and its observers; every resource is entered on `resources`.

    A device that cannot be opened exits with status 1; settings that the built parts refuse (a
    key map for another number of action dimensions, a variant for another observation) raise
    ConfigError. The session folder is created only once everything else is built."""
    spec, request, settings = plan.spec, plan.request, plan.settings
    config = settings.session
    if request.out is not None:
        request.out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(config.threads)
    try:
        env = spec.make_env(config=settings.env, task=settings.task, backend=plan.backend)
    except DeviceError as error:
        print(f"error: {error}", file=sys.stderr)
        raise SystemExit(1)
    resources.enter_context(contextlib.closing(env))
    if plan.teacher.kind == "policy":
        env = PolicyOracle(env, load_teacher_policy(plan.teacher.path, spec.name))
    if plan.resumed is not None and plan.resumed.records_frames == teachable(env).replayable:
        raise ConfigError(f"{plan.resumed.directory} ran on the real arm: resume it there (--backend real)"
                          if plan.resumed.records_frames else
                          f"{plan.resumed.directory} ran in simulation: resume it there (without --backend real); "
                          "a session on the real arm starts with --session")
    # A world that cannot be rewound keeps what the policy saw, for export (a resumed folder ran on
    # the same kind of world, checked above, so it goes on keeping it).
    frames = None
    if (request.session is not None or plan.resumed is not None) and not teachable(env).replayable:
        frames = FrameLog()
        env = FrameRecording(env, frames)
    interaction = contextlib.ExitStack()
    resources.enter_context(interaction)
    try:
        agent: Agent = make_agent(env.observation_space, env.action_space, settings.agent, settings.coach,
                                  seed=settings.agent_seed)
        teacher = make_teacher(plan, env)
    except DCoachError as error:  # the front end's, the agent's: refused as the settings they are
        raise ConfigError(str(error)) from error
    human = teacher if isinstance(teacher, KeyboardTeacher) else None
    if human is not None:
        interaction.enter_context(human)

    store = plan.resumed
    if request.session is not None:
        recording = {"records_frames": True} if frames is not None else {}
        store = SessionStore.create(request.session, spec.name,
                                    {**settings.manifest(), "commit": code_version(), **recording})
    on_pretrained = None
    if not config.quiet:
        def on_pretrained(stats: PretrainStats) -> None:
            print(f"[{spec.name} {settings.agent.variant} seed {config.seed}] "
                  f"{pretraining_line(settings.agent.demonstration_minutes, stats)}", flush=True)
    session = TeachingSession(env, agent, teacher, config.seed, on_pretrained=on_pretrained,
                              absolute=settings.teacher.absolute)
    if plan.saved_state is not None:
        session.load_state_dict(plan.saved_state)
        print(f"[{spec.name}] resumed {store.directory} at {session.steps * session.period / 60:.2f} of "
              f"{config.minutes:g} minutes, {session.corrections} corrections", flush=True)
    elif plan.resumed is not None:  # stopped between its session.json and its first state.pt
        print(f"[{spec.name}] {store.directory} stopped before its first save: starting it from the beginning "
              f"with its own settings", flush=True)

    log = CorrectionLog()
    save = None
    if store is not None:
        save = session_saver(store, log, spec.name, settings, request.teacher, frames)
        save(session, True)  # the folder holds a resumable session from the first step on (SaveError if not)
    observers: list[StepObserver] = [log]
    recorder = None
    if plan.rerun is not None:
        recorder = resources.enter_context(open_recorder(plan.rerun, teachable(env),
                                                         frame_every=request.recording.rerun_frame_every))
        observers.append(recorder)
    if human is not None:
        observers.append(human)
    return SessionParts(session=session, store=store, save=save, observers=observers, human=human,
                        interaction=interaction, recorder=recorder)


__all__ = ["SessionParts", "SessionSaver", "build_session", "make_teacher", "session_saver"]
