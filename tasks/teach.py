"""The teaching command shared by every task: plan the session from its options, build it, run it,
report and write what it did."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable, Sequence
import numpy as np

from dcoach.errors import ConfigError, DeviceError, FolderError, SaveError
from dcoach.learners import Agent
from dcoach.session import SessionRecord, run_session
from dcoach.session.summary import SessionSummary
from dcoach.registry import TaskSpec, task_spec
from tasks.build import build_session
from tasks.session_plan import SessionPlan, plan_request, plan_session
from tasks.session_request import SessionRequest
from tasks.teaching_command_line import teaching_usage_error
from tasks.session_end import finish_session


def recent_figure(record: SessionRecord, metric: str) -> str:
    """The progress line's figure: the mean cost of the last 600 steps, or the return of the last
    episode that ended (of the current one so far, before any has)."""
    if metric == "cost":
        return f"cost {np.mean(record.cost[-600:]):.4f}"
    returns = record.episode_returns()
    if returns:
        return f"return {returns[-1][2]:7.1f} (episode {returns[-1][0]})"
    current = record.episode[-1]
    so_far = sum(reward for episode, reward in zip(record.episode, record.reward) if episode == current)
    return f"return {so_far:7.1f} so far (episode {current})"


def progress_printer(task_name: str, variant: str, seed: int, minutes: float, metric: str = "cost") -> Callable:
    """The progress line every --progress-seconds: cost (or return), corrections, the autoencoder,
    and the real-time factor since the last line (which shows a slowdown) and overall."""
    previous = {"sim": None, "wall": None}
    # elapsed minutes with two decimals in a short session and at least as many as the total has
    # (0.03/0.05 min, not 0.0/0.05)
    decimals = min(3, max(1 if minutes >= 10 else 2, len(f"{minutes:g}".partition(".")[2])))

    def speed(sim_seconds: float, wall_seconds: float) -> str:
        overall = sim_seconds / max(wall_seconds, 1e-9)
        if previous["sim"] is None or wall_seconds <= previous["wall"]:
            text = f"realtime x{overall:.1f}"
        else:
            recent = (sim_seconds - previous["sim"]) / (wall_seconds - previous["wall"])
            text = f"realtime x{recent:.1f} recently, x{overall:.1f} overall"
        previous["sim"], previous["wall"] = sim_seconds, wall_seconds
        return text

    def report(sim_seconds: float, record: SessionRecord, agent: Agent, wall_seconds: float) -> None:
        figure = recent_figure(record, metric)
        label = f"[{task_name} {variant} seed {seed}] {sim_seconds / 60:5.{decimals}f}/{minutes:g} min"
        if record.demonstration and record.demonstration[-1]:
            print(f"{label}  demonstrating  {figure}  {speed(sim_seconds, wall_seconds)}",
                  flush=True)
            return
        autoencoder = ""  # C and hg-dagger train no autoencoder: nothing to show of it
        if agent.has_autoencoder and (agent.config.uses_autoencoder or agent.config.demonstrates):
            share = np.mean(record.frozen) if record.frozen else 0.0
            encoder = f"{'frozen' if agent.encoder_frozen else 'training'} ({100 * share:.0f}% frozen)"
            ae = "ae_error -" if np.isnan(agent.ae_error) else f"ae_error {agent.ae_error:.5f}"
            autoencoder = f"  {ae}  encoder {encoder}"
        print(f"{label}  {figure}  corrections {int(np.sum(record.corrected)):5d}"
              f"{autoencoder}  {speed(sim_seconds, wall_seconds)}", flush=True)
    return report


def run_teaching_command(task: str | TaskSpec, argv: Sequence[str] | None = None) -> SessionSummary:
    """Parse `argv`, teach a policy on the task, print progress and a summary, write the output
    files; with --session or --resume keep the session's folder saved throughout.

    Bad options, and a session folder that cannot be used, exit with status 2 and a message naming
    what is wrong and what is allowed; nothing in the folder is changed then."""
    spec = task_spec(task) if isinstance(task, str) else task
    return teach_plan(plan_session(spec, argv))


def teach_request(task: str | TaskSpec, request: SessionRequest) -> SessionSummary:
    """Teach the session `request` asks for, as a program asks (no command line): DCoachError for a
    request that cannot be made."""
    spec = task_spec(task) if isinstance(task, str) else task
    return teach_plan(plan_request(spec, request))


def teach_plan(plan: SessionPlan) -> SessionSummary:
    """Teach the session of a checked plan (`tasks.session_plan.plan_request`), as run_teaching_command
    does; settings that the built parts refuse exit with status 2 and one line."""
    spec, config, teacher = plan.spec, plan.settings.session, plan.request.teacher
    with contextlib.ExitStack() as resources:
        try:
            parts = build_session(plan, resources)
        except ConfigError as error:
            teaching_usage_error(spec, str(error))
        progress = None if config.quiet else progress_printer(spec.name, plan.settings.agent.variant, config.seed,
                                                              config.minutes, spec.metric)
        with parts.interaction:  # the terminal is back to normal before the summary is printed
            result = run_session(parts.session, config, progress, observers=parts.observers, controls=parts.human,
                                 pace=parts.human is not None, save=parts.save,
                                 save_failure=parts.save.failure if parts.save is not None else None)
        if parts.recorder is not None and result.stopped_by in ("SIGTERM", "SIGHUP"):
            parts.recorder.keep_serving = False  # asked to end, not to wait for viewers
        if result.steps == 0:
            print(f"[{spec.name}] stopped before the first step: nothing to write", file=sys.stderr)
            raise SystemExit(130)
        if result.interrupted:
            print(f"[{spec.name}] stopped ({result.stopped_by}) after {result.simulated_seconds / 60:.2f} "
                  "simulated minutes: writing what was done", file=sys.stderr)
            if parts.store is not None:
                # --minutes too: a resume's own default (10) may be less than the session was asked for
                print(f"[{spec.name}] continue with: python -m tasks.{spec.name} --teacher {teacher} "
                      f"--resume {parts.store.directory} --minutes {config.minutes:g}", file=sys.stderr)
        recording = plan.rerun.path if plan.rerun is not None and plan.rerun.kind == "save" else None
        try:
            return finish_session(spec.name, parts.session.env, parts.session, plan.settings, result, plan.outs,
                                  recording=recording)
        except OSError as error:  # the final files: a disk that filled up, a folder made read-only
            where = (f"; {parts.save.last_good()}, continue with: python -m tasks.{spec.name} --teacher "
                     f"{teacher} --resume {parts.store.directory} --minutes {config.minutes:g}"
                     if parts.save is not None else "")
            raise SaveError(f"writing the session's files failed ({error.filename or ''}: "
                            f"{error.strerror or error}){where}") from None


EXIT_STATUS = {None: 0, "teacher": 0, "SIGINT": 130, "SIGTERM": 143, "SIGHUP": 129}
"""Exit status by what ended the session."""
SAVE_FAILED_STATUS = 3
"""Exit status of a session stopped because writing its files failed (docs/teaching.md)."""


def main_for(task: str) -> Callable[[Sequence[str] | None], None]:
    """The `main()` of the command `python -m tasks.TASK`."""
    def main(argv: Sequence[str] | None = None) -> None:
        try:
            summary = run_teaching_command(task, argv)
        except KeyboardInterrupt:  # outside the session loop, e.g. while building the env
            print("interrupted", file=sys.stderr)
            raise SystemExit(130)
        except DeviceError as error:  # the arm is stopped (torque off), the session saved if kept
            print(f"\nerror: {error}", file=sys.stderr)
            raise SystemExit(1)
        except SaveError as error:  # the folder keeps its last good save
            print(f"\nerror: {error}", file=sys.stderr)
            raise SystemExit(SAVE_FAILED_STATUS)
        except FolderError as error:  # found only when the folder was made: nothing was taught
            print(f"error: {error}", file=sys.stderr)
            raise SystemExit(2)
        status = EXIT_STATUS[summary.stopped_by]
        if status:
            raise SystemExit(status)
    return main


__all__ = ["EXIT_STATUS", "SAVE_FAILED_STATUS", "main_for", "progress_printer", "run_teaching_command", "teach_plan", "teach_request"]
