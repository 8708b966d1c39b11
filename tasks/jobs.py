"""The jobs of an evaluation: each session a variant is taught in, or a baseline runs, and the checks
of the options every taught session takes."""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import io
import os
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dcoach.errors import CheckpointError, ConfigError, DCoachError, OptionError
from dcoach.evaluation.executor import Signalled
from dcoach.policy_teacher import PolicyOracle, TeacherSource, load_teacher_policy
from dcoach.policy_teacher import usage as teacher_usage
from dcoach.session.config import SessionConfig
from dcoach.session.contract import teachable
from dcoach.session.settings import SessionSettings, UserLayer, resolve_settings
from dcoach.session.summary import SessionSummary
from dcoach.registry import task_spec
from dcoach.registry.preset_tables import PRESETS
from dcoach.variants import is_variant, variant_names, variant_spec
from tasks.session_request import request_from_options
from tasks.teaching_command_line import read_options

BASELINES = ("ddpg", "teacher", "home")
"""Variants that are not D-COACH: stable-baselines3's DDPG on the negative cost (tasks/ddpg.py),
and the reference levels: the teacher acting itself, and the arm held at home."""


BATCH_TEACHERS = ("sim", "policy")
"""The teachers a batch of sessions (tasks.evaluate, tasks.sweep) can have: programs, not a person."""


def run_reference_job(task: str, variant: str, seed: int, minutes: float, out: Path,
                      teacher: str = "sim") -> SessionSummary:
    """The teacher's or the home pose's session: the same seeded episodes, no learning; with
    `teacher` 'policy:PATH' the teacher's session is that policy acting."""
    from dcoach.session import SessionConfig, run_fixed_policy
    from dcoach.session.summary import baseline_summary
    from tasks.session_end import write_baseline
    spec = task_spec(task)
    env = spec.make_env()
    source = TeacherSource.parse(teacher, BATCH_TEACHERS, spec.shipped_teacher)
    if source.kind == "policy":
        env = PolicyOracle(env, load_teacher_policy(source.path, task))
    home = teachable(env).home_action
    policies = {"teacher": lambda obs, info: info["teacher_action"], "home": lambda obs, info: home}
    session = SessionConfig(minutes=minutes, seed=seed)
    start = time.perf_counter()
    record = run_fixed_policy(env, seed, session.seconds, policies[variant])
    summary = baseline_summary(task, variant, env, session, record, time.perf_counter() - start,
                               metric=task_spec(task).metric)
    if variant == "teacher" and summary.success is not None:  # the teacher's own success is its rate
        summary = summary.replace(success=dataclasses.replace(summary.success,
                                                              success_rate=summary.success.teacher_success_rate))
    write_baseline(out, summary, record)
    env.close()
    return summary


def variant_values(task: str, variant: str) -> dict[str, Any]:
    """Settings a variant's sessions take beside the shared ones: the observation its spec learns
    on in a batch (COACH: the state)."""
    observation = variant_spec(variant).batch_observation if is_variant(variant) else None
    return {f"{task_spec(task).env_config.__name__}.obs": observation} if observation is not None else {}


EVALUATION_OPTIONS = ("--teacher", "--variant", "--seed", "--minutes", "--out", "--force", "--session", "--resume",
                      "--torch-threads", "--quiet", "--demonstration-minutes", "--backend", "--keyboard")
"""Session options this script sets itself (or that a batch of simulated sessions cannot take)."""


def split_session_options(argv: list[str]) -> tuple[list[str], list[str]]:
    """The command line -> (the command's own options, the options after '--' for every session)."""
    if "--" not in argv:
        return argv, []
    index = argv.index("--")
    return argv[:index], argv[index + 1:]


def add_preset_option(parser: argparse.ArgumentParser) -> None:
    """--preset for a command that runs sessions: it becomes every taught session's --preset."""
    parser.add_argument("--preset", choices=PRESETS, default=None,
                        help="the sessions' preset: tuned or paper (default: tuned)")


def add_teacher_option(parser: argparse.ArgumentParser) -> None:
    """--teacher for a command that runs a batch of sessions: every taught session's, and the
    'teacher' baseline's, teacher."""
    parser.add_argument("--teacher", default="sim", metavar="sim|policy[:PATH]",
                        help="who teaches: sim (the expert) or an image policy (default: sim)")


def resolve_batch_teacher(task: str, text: str) -> str:
    """--teacher TEXT of a batch -> 'sim' or 'policy:ABSOLUTE PATH' (the checkpoint loaded once to
    check it); ConfigError or CheckpointError say what is wrong."""
    spec = task_spec(task)
    if text == "keyboard":
        raise ConfigError(f"--teacher keyboard: a batch of sessions is taught by a program; allowed: "
                          f"{', '.join(teacher_usage(k, spec.shipped_teacher) for k in BATCH_TEACHERS)}. A person "
                          f"teaches one session at a time: python -m tasks.{task} --teacher keyboard")
    source = TeacherSource.parse(text, tuple(k for k in spec.teachers if k in BATCH_TEACHERS), spec.shipped_teacher)
    if source.kind == "sim":
        return "sim"
    load_teacher_policy(source.path, task)
    return f"policy:{source.path}"


def parse_with_session_options(parser: argparse.ArgumentParser, argv: list[str] | None) -> argparse.Namespace:
    """Parse a command that passes the options after '--' to every session (evaluate, sweep: its
    parser has `add_preset_option` and `add_teacher_option`): the namespace gets them as
    `session_options` (its --preset first, if given), its task, variants and teacher are checked
    (`teacher` becomes 'sim' or 'policy:ABSOLUTE PATH')."""
    own, session_options = split_session_options(sys.argv[1:] if argv is None else list(argv))
    args = parser.parse_args(own)
    if args.preset is not None:
        session_options = ["--preset", args.preset, *session_options]
    args.session_options = session_options
    try:
        args.teacher = check_batch(args.task, args.variants, args.teacher)
    except (ConfigError, CheckpointError) as error:
        parser.error(str(error))
    return args


def check_batch(task: str, variants: Sequence[str], teacher: str) -> str:
    """Check a batch's task, variants and teacher (ConfigError, CheckpointError); its teacher as
    'sim' or 'policy:ABSOLUTE PATH'."""
    task_spec(task)
    unknown = [v for v in variants if v not in variant_names() + BASELINES]
    if unknown:
        raise ConfigError(f"unknown variant(s) {', '.join(unknown)}; allowed: {', '.join(variant_names() + BASELINES)}")
    return resolve_batch_teacher(task, teacher)


def session_layer(task: str, options: Sequence[str], where: str = "options after '--'") -> UserLayer:
    """The user layer of the session options a batch's command line gives (`python -m tasks.TASK`'s
    options): ConfigError for one that this script sets itself or that the teaching command refuses;
    `where` names where the command line gave them."""
    refused = sorted({o.split("=")[0] for o in options if o.split("=")[0] in EVALUATION_OPTIONS})
    if refused:
        raise ConfigError(f"session option(s) {', '.join(refused)} are set by the evaluation itself (--teacher, "
                          "--seed and --minutes are its own options, before '--'); after '--' give only the settings "
                          "to evaluate (for example --error-magnitude 0.4)")
    spec = task_spec(task)
    try:
        return request_from_options(spec, read_options(spec, list(options))).user
    except OptionError as error:
        raise ConfigError(f"bad session {where} ({' '.join(options)}): python -m tasks.{task}: error: "
                          f"{error}") from None


def job_settings(task: str, variant: str, seed: int, minutes: float, layer: UserLayer,
                 demonstration_minutes: float = 2.0) -> SessionSettings:
    """The record of one taught session of a batch: the batch's own values (variant, seed, minutes,
    one quiet PyTorch thread; basic's demonstration), the variant's, then the user's `layer` over
    them, checked (ConfigError, CheckpointError: what a session refuses)."""
    own: dict[str, Any] = {"AgentConfig.variant": variant, "SessionConfig.seed": seed, "SessionConfig.minutes": minutes,
                           "SessionConfig.quiet": True, "SessionConfig.torch_threads": 1,
                           **variant_values(task, variant)}
    if variant_spec(variant).demonstrates:
        own["AgentConfig.demonstration_minutes"] = demonstration_minutes
    settings = resolve_settings(task_spec(task), UserLayer(own).over(layer))
    settings.check()
    return settings


def baseline_held_out(variant: str, layer: UserLayer) -> tuple[int, float]:
    """The held-out episodes and interval [simulated min] a batch's session options (`layer`) give a
    learning baseline, checked (ConfigError); (0, 0.0) for the reference levels, which do not learn."""
    if variant != "ddpg":
        return 0, 0.0
    values = layer.values
    episodes = values.get("SessionConfig.held_out_episodes", SessionConfig.held_out_episodes)
    every = values.get("SessionConfig.held_out_every", SessionConfig.held_out_every)
    SessionConfig(held_out_episodes=episodes, held_out_every=every)  # raises ConfigError on bad values
    return episodes, every


def check_session_options(task: str, variants: list[str], options: Sequence[str],
                          where: str = "options after '--'") -> UserLayer:
    """The user layer of `options` (`session_layer`), checked by making every taught variant's
    record of it: ConfigError naming the options and what is wrong."""
    layer = session_layer(task, options, where)
    check_layer(task, variants, layer, f"session {where} ({' '.join(options)})")
    return layer


def check_layer(task: str, variants: Sequence[str], layer: UserLayer, what: str) -> None:
    """Raise ConfigError unless every taught variant's session takes `layer` (`what` names it)."""
    for variant in (v for v in variants if v not in BASELINES):
        try:
            job_settings(task, variant, 0, SessionConfig.minutes, layer)
        except DCoachError as error:
            raise ConfigError(f"{what} are not valid for variant {variant}: {error}") from None


@dataclass(frozen=True)
class SessionJob:
    """One session of an evaluation: a taught variant, or a baseline."""

    task: str
    variant: str
    seed: int
    minutes: float
    out: Path
    """The session's own folder."""
    settings: Mapping[str, Any] | None = None
    """A taught session's record, serialised (`SessionSettings.to_dict`); None for a baseline."""
    teacher: str = "sim"
    """'sim' or 'policy:PATH': the taught sessions' teacher, and the teacher baseline's policy."""
    held_out: tuple[int, float] = (0, 0.0)
    """A learning baseline's (DDPG's) held-out episodes and their interval [simulated min], as the
    batch's session options give them (`baseline_held_out`); taught sessions carry theirs in `settings`."""


def run_session_job(job: SessionJob) -> SessionSummary:
    """One session in a worker process; its summary (with the folder it wrote)."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    task, variant, seed, minutes, out = job.task, job.variant, job.seed, job.minutes, job.out
    if variant in BASELINES:
        if variant == "ddpg":
            from tasks.ddpg import run_ddpg
            episodes, every = job.held_out
            summary = run_ddpg(task, task_spec(task).make_env, seed, minutes, out, held_out_episodes=episodes,
                               held_out_every=every)
        else:
            summary = run_reference_job(task, variant, seed, minutes, out, job.teacher)
        return summary.replace(session_dir=str(out))
    from tasks.session_plan import plan_request
    from tasks.session_request import SessionRequest
    from tasks.teach import teach_plan
    spec = task_spec(task)
    # the batch owns its session folders: a session run again replaces its own files (force)
    request = SessionRequest(teacher=job.teacher, out=out, force=True,
                             settings=SessionSettings.from_dict(spec, job.settings))
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # the progress bar is the only output
            summary = teach_plan(plan_request(spec, request))
    except DCoachError as error:  # a worker's session its record cannot make: fail the evaluation
        raise RuntimeError(f"the {variant} session of seed {seed} cannot be made: {error}") from None
    return summary.replace(session_dir=str(out))


def stop_if_signalled(summary: SessionSummary) -> None:
    """A session that stopped on SIGINT or SIGTERM got the signal alone (sent to its worker): the
    evaluation stops too."""
    if summary.stopped_by in ("SIGINT", "SIGTERM", "SIGHUP"):
        raise Signalled(summary.stopped_by)
