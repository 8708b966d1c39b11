"""The one engine of a batch of sessions (python -m tasks.sweep, python -m tasks.evaluate, the
studies' parts): a request, its plan (every point x variant x session a resolved record, checked
before anything runs), its folder (started, resumed, grown or refused), and the run of the
sessions the folder lacks on an executor, each session's result kept as it ends.

An evaluation is a batch of one point (no grid) in an `EvaluationFolder`; a sweep's folder is a
`SweepFolder`. The commands write their own figures from the finished sessions."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dcoach.agent import AgentConfig
from dcoach.errors import ConfigError
from dcoach.evaluation.executor import Executor, Failure, JobFailed
from dcoach.evaluation.grid import GridAxis, Point, check_grid_options, grid_points
from dcoach.evaluation.sweep import RECORDS, SweepFolder
from dcoach.registry import task_spec
from dcoach.session.settings import SessionSettings, UserLayer
from dcoach.session.summary import SessionSummary
from tasks.jobs import (BASELINES, SessionJob, baseline_held_out, check_layer, check_session_options, job_settings, run_session_job,
                        stop_if_signalled)
from tasks.teaching_command_line import user_layer_of
from tasks.teaching_options import option_names


@dataclass(frozen=True)
class SweepRequest:
    """A batch of sessions, whoever asks for it (tasks.sweep's command line, a study's part,
    tasks.evaluate: the grid of no option), JSON-ready with `to_dict`. `session_options` are the
    options every session takes, as `python -m tasks.TASK` takes them (the folder keeps them for
    people, and its sessions' records)."""

    task: str
    out: Path
    variants: tuple[str, ...] = ("A",)
    grid: tuple[str, ...] = ()
    sessions: int = 7
    minutes: float = 15.0
    executor: str = "local"
    workers: int = os.cpu_count() or 1
    retries: int = 2
    teacher: str = "sim"
    """'sim' or 'policy:ABSOLUTE PATH' (`tasks.jobs.check_batch` makes it so)."""
    seed: int = 0
    demonstration_minutes: float = AgentConfig.demonstration_minutes
    session_options: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {**dataclasses.asdict(self), "out": str(self.out)}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "SweepRequest":
        return cls(**{**data, "out": Path(data["out"]), **{key: tuple(data[key]) for key in
                                                          ("variants", "grid", "session_options") if key in data}})


@dataclass(frozen=True)
class SweepPlan:
    """A batch request, checked: its grid's points, each point's user layer, its folder's manifest."""

    request: SweepRequest
    axes: list[GridAxis]
    points: list[Point]
    layers: dict[Point, UserLayer]
    manifest: dict[str, Any]

    def settings(self, point: Point, variant: str, index: int) -> SessionSettings:
        """The record of session `index` of `variant` at `point`."""
        request = self.request
        return job_settings(request.task, variant, request.seed + index, request.minutes, self.layers[point],
                            request.demonstration_minutes)

    def legacy_records(self) -> dict[str, dict[str, Any]]:
        """Each point's and variant's record with none of the user's settings but the preset, each
        setting with a legacy value at it: what a setting added since a folder was made meant for
        its sessions (they ran as the code did before it existed)."""
        request = self.request
        return {f"{point.folder}/{variant}": job_settings(
                    request.task, variant, request.seed, request.minutes, UserLayer(preset=self.layers[point].preset),
                    request.demonstration_minutes).comparable_as_legacy()
                for point in self.points for variant in request.variants if variant not in BASELINES}


def plan_sweep(request: SweepRequest, version: str) -> SweepPlan:
    """Check a batch's request by making every point's and variant's session record: ConfigError
    says what is wrong and what is allowed."""
    if request.sessions < 1 or request.workers < 1 or request.retries < 0 or not request.minutes > 0:
        raise ConfigError("--sessions, --workers and --minutes must be positive, --retries >= 0")
    spec = task_spec(request.task)
    axes = [GridAxis.parse(text) for text in request.grid]
    check_grid_options(axes, option_names(spec), request.task)
    points = grid_points(axes)
    layer = check_session_options(request.task, list(request.variants), request.session_options)
    layers = {}
    for point in points:
        try:
            layers[point] = layer.over(user_layer_of(spec, point.values))
        except ConfigError as error:
            raise ConfigError(f"bad session options of --grid {point.label}: {error}") from None
        check_layer(request.task, request.variants, layers[point], f"session options of --grid {point.label}")
        for variant in request.variants:
            try:
                baseline_held_out(variant, layers[point])
            except ConfigError as error:
                raise ConfigError(f"bad session options after '--' for {variant} ({' '.join(request.session_options)}): "
                                  f"{error}") from None
    plan = SweepPlan(request, axes, points, layers, {})
    manifest = {"task": request.task, "variants": list(request.variants), "sessions": request.sessions,
                "minutes": request.minutes, "seed": request.seed,
                "grid": {axis.option: list(axis.values) for axis in axes},
                "session_options": list(request.session_options),
                "demonstration_minutes": request.demonstration_minutes, "teacher": request.teacher,
                "code_version": version,
                RECORDS: {f"{point.folder}/{variant}": plan.settings(point, variant, 0).comparable()
                          for point in points for variant in request.variants if variant not in BASELINES}}
    return dataclasses.replace(plan, manifest=manifest)


Session = tuple[Point, str, int]
"""One session of a batch: its point, variant and index (its seed is the request's seed + index)."""


@dataclass(frozen=True)
class Batch:
    """A planned batch in its opened folder: what is done already and what is left to run."""

    plan: SweepPlan
    folder: SweepFolder
    version: str
    """The code the batch runs (`code_version`), kept with each result."""
    todo: list[Session]
    grown_from: int | None
    """The session count a variant the folder had when this request grows it, else None."""

    @property
    def total(self) -> int:
        """Every session of the batch, done or not."""
        return len(self.plan.points) * len(self.plan.request.variants) * self.plan.request.sessions

    @property
    def done_before(self) -> int:
        """Sessions the folder had finished before this run."""
        return self.total - len(self.todo)

    def growth(self) -> str | None:
        """What growing the folder adds (None when it does not grow), for people."""
        if self.grown_from is None:
            return None
        request = self.plan.request
        return (f"growing the {self.folder.noun} in {request.out} from {self.grown_from} to {request.sessions} "
                f"sessions a variant (seeds {request.seed + self.grown_from}-{request.seed + request.sessions - 1} "
                "added)")

    def run(self, executor: Executor, on_failure: Callable[[Session, Failure], None] | None = None) -> None:
        """Run the sessions left on `executor`, each result saved in the folder as it ends. A
        session that failed on every attempt is saved in the folder's failures, then given to
        `on_failure` (the batch goes on), or, without it, raises JobFailed (every session stops).
        A stop (Ctrl-C, SIGTERM, SIGHUP) raises Stopped once the running sessions have stopped."""
        request = self.plan.request
        jobs = [SessionJob(request.task, variant, request.seed + index, request.minutes,
                           self.folder.session_dir(point, variant, index),
                           None if variant in BASELINES else self.plan.settings(point, variant, index).to_dict(),
                           request.teacher, baseline_held_out(variant, self.plan.layers[point]))
                for point, variant, index in self.todo]
        by_folder = {str(job.out): session for job, session in zip(jobs, self.todo)}

        def keep(summary: SessionSummary) -> None:
            stop_if_signalled(summary)
            self.folder.save_result(*by_folder[summary.session_dir], summary, self.version)

        def failed(failure: Failure) -> None:
            session = by_folder[str(failure.job.out)]
            self.folder.save_failure(*session, failure.attempts, failure.error)
            if on_failure is None:
                raise JobFailed(failure)
            on_failure(session, failure)

        if jobs:
            executor.run(run_session_job, jobs, on_result=keep, on_failure=failed)

    def summaries(self, point: Point) -> list[SessionSummary]:
        """The finished sessions' summaries at `point`, variant by variant in the request's order,
        then by seed, each with the folder it wrote its files in."""
        request = self.plan.request
        return [summary.replace(session_dir=str(self.folder.session_dir(point, variant, index)))
                for variant in request.variants for index in range(request.sessions)
                if (summary := self.folder.result(point, variant, index)) is not None]


def open_batch(plan: SweepPlan, folder: SweepFolder) -> Batch:
    """Open the folder of a planned batch (`plan_sweep`): a new folder starts, a folder of the same
    request resumes (or grows, for more sessions), another is refused (ConfigError naming what
    differs, before anything is written)."""
    request = plan.request
    grown_from = folder.open(plan.manifest, plan.legacy_records())
    todo = folder.unfinished(plan.points, list(request.variants), request.sessions)
    return Batch(plan, folder, plan.manifest["code_version"], todo, grown_from)
