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
from dataclasses import dataclass
from pathlib import Path

from dcoach.errors import CheckpointError, ConfigError
from dcoach.evaluation.executor import Signalled
from dcoach.policy_teacher import PolicyOracle, TeacherSource, load_teacher_policy
from dcoach.policy_teacher import usage as teacher_usage
from dcoach.session.contract import teachable
from dcoach.session.summary import SessionSummary
from dcoach.tasks import task_spec
from dcoach.tasks.presets import PRESETS
from dcoach.variants import variant_names, variant_spec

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
    from tasks.summaries import write_baseline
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


def variant_options(variant: str) -> list[str]:
    """Options a variant's sessions take beside the shared ones: the observation its spec learns
    on in a batch (COACH: the state)."""
    observation = variant_spec(variant).batch_observation
    return ["--obs", observation] if observation is not None else []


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
    """Parse a command that passes the options after '--' to every session (evaluate, sweep): the
    namespace gets them as `session_options` (its --preset first, if given), its task, variants and
    teacher are checked (`teacher` becomes 'sim' or 'policy:ABSOLUTE PATH')."""
    own, session_options = split_session_options(sys.argv[1:] if argv is None else list(argv))
    args = parser.parse_args(own)
    if getattr(args, "preset", None) is not None:
        session_options = ["--preset", args.preset, *session_options]
    args.session_options = session_options
    try:
        task_spec(args.task)
        allowed = variant_names() + BASELINES
        unknown = [v for v in args.variants if v not in allowed]
        if unknown:
            raise ConfigError(f"unknown variant(s) {', '.join(unknown)}; allowed: {', '.join(allowed)}")
        args.teacher = resolve_batch_teacher(args.task, args.teacher)
    except (ConfigError, CheckpointError) as error:
        parser.error(str(error))
    return args


def check_session_options(task: str, variants: list[str], options: list[str],
                          where: str = "options after '--'") -> None:
    """Raise ConfigError unless `options` are valid options of `python -m tasks.TASK` for every
    taught variant and none of them is one this script sets itself; `where` names where the
    command line gave them."""
    refused = sorted({o.split("=")[0] for o in options if o.split("=")[0] in EVALUATION_OPTIONS})
    if refused:
        raise ConfigError(f"session option(s) {', '.join(refused)} are set by the evaluation itself (--teacher, "
                          "--seed and --minutes are its own options, before '--'); after '--' give only the settings "
                          "to evaluate (for example --error-magnitude 0.4)")
    from dcoach.errors import DCoachError
    from tasks.settings import settings_from_args, teaching_parser
    spec = task_spec(task)
    parser = teaching_parser(spec, options)  # the variants' own options set no preset
    for variant in (v for v in variants if v not in BASELINES):
        errors = io.StringIO()
        try:
            with contextlib.redirect_stderr(errors):
                args = parser.parse_args(["--teacher", "sim", "--variant", variant,
                                          *variant_options(variant), *options])
            settings_from_args(args, spec).check()
        except SystemExit:
            lines = errors.getvalue().strip().splitlines()
            raise ConfigError(f"bad session {where} ({' '.join(options)}): "
                              f"{lines[-1] if lines else 'invalid'}") from None
        except DCoachError as error:
            raise ConfigError(f"session {where} ({' '.join(options)}) are not valid for variant "
                              f"{variant}: {error}") from None


@dataclass(frozen=True)
class SessionJob:
    """One session of an evaluation: a taught variant, or a baseline."""

    task: str
    variant: str
    seed: int
    minutes: float
    out: Path
    """The session's own folder."""
    demonstration_minutes: float = 2.0
    """basic: the demonstration's share of the minutes."""
    session_options: tuple[str, ...] = ()
    """Options for every taught session, as `python -m tasks.TASK` takes them."""
    teacher: str = "sim"
    """'sim' or 'policy:PATH': the taught sessions' teacher, and the teacher baseline's policy."""


def run_session_job(job: SessionJob) -> SessionSummary:
    """One session in a worker process; its summary (with the folder it wrote)."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    task, variant, seed, minutes, out = job.task, job.variant, job.seed, job.minutes, job.out
    demonstration_minutes, session_options = job.demonstration_minutes, job.session_options
    from tasks.teach import run_teaching_command
    if variant in BASELINES:
        if variant == "ddpg":
            from tasks.ddpg import run_ddpg
            summary = run_ddpg(task, task_spec(task).make_env, seed, minutes, out)
        else:
            summary = run_reference_job(task, variant, seed, minutes, out, job.teacher)
        return summary.replace(session_dir=str(out))
    argv = ["--teacher", job.teacher, "--quiet", "--torch-threads", "1", "--variant", variant, "--seed", str(seed),
            "--minutes", str(minutes), "--out", str(out), *variant_options(variant)]
    argv.append("--force")  # the batch owns its session folders: a session run again replaces its own files
    if variant_spec(variant).demonstrates:
        argv += ["--demonstration-minutes", str(demonstration_minutes)]
    argv += list(session_options)
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # the progress bar is the only output
            summary = run_teaching_command(task, argv)
    except SystemExit as stop:  # a worker that exits would hang the pool: fail the evaluation instead
        raise RuntimeError(f"the {variant} session of seed {seed} exited with status {stop.code}") from None
    return summary.replace(session_dir=str(out))


def stop_if_signalled(summary: SessionSummary) -> None:
    """A session that stopped on SIGINT or SIGTERM got the signal alone (sent to its worker): the
    evaluation stops too."""
    if summary.stopped_by in ("SIGINT", "SIGTERM", "SIGHUP"):
        raise Signalled(summary.stopped_by)
