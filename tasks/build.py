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
from dcoach.errors import ConfigError, DCoachError, DeviceError
from dcoach.learners import Agent, make_agent
from dcoach.session import (CorrectionLog, SessionRecord, SessionResult, SessionStore, StepObserver,
                            TeachingSession)
from dcoach.session.background import BackgroundWriter
from dcoach.session.contract import teachable
from dcoach.session.keys import KeyboardTeacher
from dcoach.session.loop import Teacher
from dcoach.policy_teacher import PolicyOracle, load_teacher_policy
from dcoach.teachers import SimulatedTeacher
from dcoach.viz import open_front_end, open_recorder
from dcoach.session.summary import return_figures, summarise
from dcoach.tasks import task_spec
from tasks.settings import SessionPlan, SessionSettings
from tasks.summaries import pretraining_line, write_outputs

if TYPE_CHECKING:
    from dcoach.viz.recorder import SessionRecorder


@dataclass
class SessionParts:
    """What a teaching command runs."""

    session: TeachingSession
    store: SessionStore | None
    """The session folder (--session or --resume), saved throughout."""
    save: Callable[[TeachingSession, bool], None] | None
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
        return SimulatedTeacher(settings.teacher, np.random.default_rng(settings.teacher_seed),
                                period=teachable(env).control_period)
    key_map = plan.key_map
    if key_map.action_size != env.action_space.shape[0]:
        raise ConfigError(f"the key map corrects {key_map.action_size} action dimensions; this task has "
                          f"{env.action_space.shape[0]}")
    return KeyboardTeacher(key_map, open_front_end(plan.args.keyboard, env.unwrapped, key_map))


def session_saver(store: SessionStore, log: CorrectionLog, task_name: str,
                  settings: SessionSettings) -> Callable[[TeachingSession, bool], None]:
    """save(session, final) for run_session: a snapshot of the session is taken at once; its
    files (state, new corrections, summary, costs, policy) are written in the background, or
    before returning when final."""
    writer = BackgroundWriter()
    metric = task_spec(task_name).metric

    def save(session: TeachingSession, final: bool) -> None:
        state = session.state_dict()  # a deep copy: the loop may go on while it is written
        corrections = log.take()
        record = SessionRecord.from_state(session.record.state_dict())
        network = copy.deepcopy(session.agent.policy)
        result = SessionResult(record=record, wall_seconds=session.wall_seconds)
        running = summarise(task_name, session.agent, settings.session, session.period, result, None, None,
                            preset=settings.preset, settings=settings.resolved(), metric=metric,
                            returns=return_figures(session.env, settings.session, record, references=False)
                            if metric == "return" else None)

        def write() -> None:
            store.save(state, corrections)
            write_outputs(store.directory, running, record, network)

        writer.submit(write, on_error=lambda error: log.give_back(corrections))
        if final:
            writer.wait()
    return save


def build_session(plan: SessionPlan, resources: contextlib.ExitStack) -> SessionParts:
    """The session of `plan`, its folder and its observers; every resource is entered on `resources`.

    A device that cannot be opened exits with status 1; settings that the built parts refuse (a
    key map for another number of action dimensions, a variant for another observation) exit through
    the plan's parser (status 2). The session folder is created only once everything else is built."""
    spec, args, settings = plan.spec, plan.args, plan.settings
    config = settings.session
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(config.threads)
    try:
        env = spec.make_env(config=settings.env, task=settings.task, backend=plan.backend)
    except DeviceError as error:
        print(f"error: {error}", file=sys.stderr)
        raise SystemExit(1)
    resources.enter_context(contextlib.closing(env))
    if plan.teacher.kind == "policy":
        env = PolicyOracle(env, load_teacher_policy(plan.teacher.path, spec.name))
    interaction = contextlib.ExitStack()
    resources.enter_context(interaction)
    try:
        agent: Agent = make_agent(env.observation_space, env.action_space, settings.agent, settings.coach,
                                  seed=settings.agent_seed)
        teacher = make_teacher(plan, env)
    except DCoachError as error:
        plan.parser.error(str(error))
    human = teacher if isinstance(teacher, KeyboardTeacher) else None
    if human is not None:
        interaction.enter_context(human)

    store = plan.resumed
    if args.session is not None:
        store = SessionStore.create(args.session, spec.name, settings.manifest())
    on_pretrained = None
    if not config.quiet:
        def on_pretrained(stats: PretrainStats) -> None:
            print(f"[{spec.name} basic seed {config.seed}] "
                  f"{pretraining_line(settings.agent.demonstration_minutes, stats)}", flush=True)
    session = TeachingSession(env, agent, teacher, config.seed, on_pretrained=on_pretrained)
    if plan.saved_state is not None:
        session.load_state_dict(plan.saved_state)
        print(f"[{spec.name}] resumed {store.directory} at {session.steps * session.period / 60:.2f} of "
              f"{config.minutes:g} minutes, {session.corrections} corrections", flush=True)

    log = CorrectionLog()
    save = None
    if store is not None:
        save = session_saver(store, log, spec.name, settings)
        save(session, True)  # the folder holds a resumable session from the first step on
    observers: list[StepObserver] = [log]
    recorder = None
    if plan.rerun is not None:
        recorder = resources.enter_context(open_recorder(plan.rerun, teachable(env),
                                                         frame_every=args.rerun_frame_every))
        observers.append(recorder)
    if human is not None:
        observers.append(human)
    return SessionParts(session=session, store=store, save=save, observers=observers, human=human,
                        interaction=interaction, recorder=recorder)


__all__ = ["SessionParts", "build_session", "make_teacher", "session_saver"]
