"""Option sweeps: a grid over session options, its points' results kept one file a session (so a
sweep resumes), and the figures per point and variant (a CSV, a Markdown table, a plot per option).
"""

from __future__ import annotations

import csv
import difflib
import io
import itertools
import json
import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dcoach.atomic_files import write_atomically
from dcoach.errors import ConfigError, FolderError
from dcoach.folders import refuse_kind
from dcoach.evaluation.metrics import effort_figures, final_value, record_entry, session_curve
from dcoach.evaluation.spread import Spread
from dcoach.evaluation.variant_figures import SessionFigures, VariantRecord, variant_record
from dcoach.scoring import COST, Metric, metric_named
from dcoach.session.summary import SessionSummary

MANIFEST_FILE = "sweep.json"
RESULTS_FOLDER = "results"
SESSIONS_FOLDER = "sessions"
FAILURES_FOLDER = "failures"


@dataclass(frozen=True)
class GridAxis:
    """One swept option: `--grid error-magnitude=0.1,0.3` sweeps --error-magnitude over 0.1 and 0.3."""

    option: str
    """The session option without its dashes ('error-magnitude')."""
    values: tuple[str, ...]

    @classmethod
    def parse(cls, text: str) -> "GridAxis":
        name, separator, values = text.partition("=")
        name = name.strip().lstrip("-")
        items = tuple(value.strip() for value in values.split(",") if value.strip())
        if not separator or not name or not items:
            raise ConfigError(f"--grid takes OPTION=VALUE,VALUE,... (e.g. error-magnitude=0.1,0.3), got {text!r}")
        if len(set(items)) != len(items):
            raise ConfigError(f"--grid {name}: a value appears twice in {values!r}")
        return cls(option=name, values=items)


@dataclass(frozen=True)
class Point:
    """One point of a grid: a value for each swept option."""

    values: tuple[tuple[str, str], ...]
    """(option, value) pairs, in the grid's order."""

    @property
    def options(self) -> list[str]:
        """The point's session options: ['--error-magnitude', '0.1', ...] (a boolean value 'true'
        or 'false' becomes --option / --no-option)."""
        options: list[str] = []
        for option, value in self.values:
            if value.lower() in ("true", "false"):
                options.append(f"--{option}" if value.lower() == "true" else f"--no-{option}")
            else:
                options += [f"--{option}", value]
        return options

    @property
    def label(self) -> str:
        """'error-magnitude=0.1 learning-rate=0.002' ('defaults' for the grid of no option)."""
        return " ".join(f"{option}={value}" for option, value in self.values) or "defaults"

    @property
    def folder(self) -> str:
        """The point's folder name under results/ and sessions/."""
        return ",".join(f"{option}={value}" for option, value in self.values).replace("/", "_") or "defaults"


def check_grid_options(axes: list[GridAxis], options: Iterable[str], task: str = "TASK") -> None:
    """Raise ConfigError for an axis that does not name one of the session `options` exactly
    (names without dashes): an abbreviation would sweep the right option under a wrong key."""
    options = sorted(set(options))
    for axis in axes:
        if axis.option not in options:
            close = difflib.get_close_matches(axis.option, options, n=3, cutoff=0.6)
            close = close or [option for option in options if option.startswith(axis.option)][:3]
            raise ConfigError(f"--grid {axis.option}: no session option has that name (give it in full, without "
                              "dashes" + (f"; did you mean {' or '.join(close)}?" if close else
                                         f"; python -m tasks.{task} --help lists them") + ")")


def grid_points(axes: list[GridAxis]) -> list[Point]:
    """Every combination of the axes' values (one point of no option without axes)."""
    names = [axis.option for axis in axes]
    if len(set(names)) != len(names):
        raise ConfigError(f"--grid names an option twice: {', '.join(names)}")
    return [Point(tuple(zip(names, combination))) for combination in itertools.product(*(a.values for a in axes))]


MANIFEST_DEFAULTS: dict[str, Any] = {"teacher": "sim"}
"""What a manifest written before a key existed meant by it."""


RECORDS = "records"
"""The manifest's key of each point's and variant's session record (`SessionSettings.comparable`),
by 'POINT/VARIANT'; a folder made before it existed has none."""


def manifest_differences(saved: dict[str, Any], asked: dict[str, Any],
                         label: Callable[[str], str] = str, defaults: Mapping[str, dict] | None = None) -> list[str]:
    """What differs between a sweep folder's manifest and the sweep asked for (the code version may).
    Where both hold their sessions' records, the records are compared, setting by setting, and
    the session options that made them are not (two spellings of the same settings agree);
    `label` names a record's 'POINT/VARIANT' in the message; `defaults` (`record_differences`)
    what a setting that the folder's records lack meant for their sessions."""
    saved, asked = {**MANIFEST_DEFAULTS, **saved}, {**MANIFEST_DEFAULTS, **asked}
    by_records = RECORDS in saved and RECORDS in asked
    ignored = {"code_version", RECORDS} | ({"session_options"} if by_records else set())
    keys = sorted((set(saved) | set(asked)) - ignored)
    differences = [f"{key}: the folder has {saved.get(key)!r}, this command {asked.get(key)!r}" for key in keys
                   if saved.get(key) != asked.get(key)]
    if by_records:
        differences += record_differences(saved[RECORDS], json.loads(json.dumps(asked[RECORDS])), label,
                                          json.loads(json.dumps(defaults or {})))
    return differences


def _flat(record: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """A nested record as {'settings.agent.ae_threshold': 0.005, ...}."""
    flat: dict[str, Any] = {}
    for key, value in record.items():
        if isinstance(value, dict):
            flat.update(_flat(value, f"{prefix}{key}."))
        else:
            flat[f"{prefix}{key}"] = value
    return flat


def record_differences(saved: dict[str, dict], asked: dict[str, dict],
                       label: Callable[[str], str] = str, defaults: Mapping[str, dict] | None = None) -> list[str]:
    """Each setting that differs between the records of the same point and variant, as
    'POINT/VARIANT agent.ae_threshold: the folder has 0.005, this command 0.007' (`label`
    names the 'POINT/VARIANT'). A setting the folder's record lacks was added since its sessions
    ran, as its default did: it compares as `defaults`' record of the same name has it (the
    record of no user setting; without one, as missing)."""
    differences = []
    for name in sorted(set(saved) & set(asked)):
        had, wants = {**_flat((defaults or {}).get(name, {})), **_flat(saved[name])}, _flat(asked[name])
        differences += [f"{label(name)} {key.removeprefix('settings.')}: the folder has {had.get(key)!r}, this command "
                        f"{wants.get(key)!r}" for key in sorted(set(had) | set(wants)) if had.get(key) != wants.get(key)]
    return differences


class SweepFolder:
    """DIR/sweep.json (what the sweep is), DIR/results/POINT/VARIANT-I.json (one finished session's
    summary each, written atomically as it ends), DIR/sessions/POINT/VARIANT-I/ (its files),
    DIR/failures/ (sessions that failed on every attempt: tried again by the next run)."""

    manifest_file = MANIFEST_FILE
    noun, kind = "sweep", "a sweep"
    """What the folder holds, for messages."""
    markers: tuple[str, ...] = (MANIFEST_FILE,)
    """The folder kinds' marker files (dcoach.folders.FOLDER_KINDS) this folder may hold."""
    restart = "Give another --out, or the same settings to continue it"
    """How to go on after a refusal, for the command that opens the folder."""
    results_pattern = "*/*.json"
    """The result files under results/, whatever their point."""

    def __init__(self, directory: Path):
        self.directory = Path(directory)

    def point_part(self, point: Point) -> str:
        """The point's folder under results/, sessions/ and failures/."""
        return point.folder

    def record_label(self, name: str) -> str:
        """A manifest's record key ('POINT/VARIANT') as a message names it."""
        return name

    def open(self, manifest: dict[str, Any], defaults: Mapping[str, dict] | None = None) -> int | None:
        """Start the sweep in the folder, or continue the one there, or grow it by more sessions a
        variant (session i keeps its seed, so the finished ones stay valid). Returns the session
        count the folder had when it grows, else None. A different sweep, or fewer sessions, is
        refused (ConfigError naming what differs); `defaults`: each record with no user setting,
        what a setting added since the folder was made meant for its sessions."""
        path = self.directory / self.manifest_file
        try:
            refuse_kind(self.directory, self.kind, "--out", *self.markers)
        except FolderError as error:
            raise ConfigError(str(error)) from None
        if path.exists():
            saved = _read_record(path)
            if saved is None or not MANIFEST_CORE <= saved.keys():
                raise ConfigError(f"{path} is damaged (not the JSON this testbed writes): give another --out, or "
                                  f"remove the folder to start the {self.noun} again")
            had, asked = saved.get("sessions"), manifest.get("sessions")
            counted = isinstance(had, int) and isinstance(asked, int)
            grows, shrinks = counted and asked > had, counted and asked < had
            differences = manifest_differences({**saved, "sessions": asked} if grows else saved, manifest,
                                               self.record_label, defaults)
            if differences:
                raise ConfigError(f"{self.directory} holds another {self.noun}; " + "; ".join(differences)
                                  + (f" ({self.kind} grows by more sessions but does not shrink)" if shrinks else "")
                                  + f". {self.restart}")
            upgrade = RECORDS in manifest and RECORDS not in saved  # made before the folders kept records
            if upgrade:
                saved = {**saved, RECORDS: manifest[RECORDS]}
            if grows or upgrade:
                write_atomically(path, lambda stream: json.dump({**saved, "sessions": asked}, stream, indent=2))
            return had if grows else None
        self.directory.mkdir(parents=True, exist_ok=True)
        write_atomically(path, lambda stream: json.dump(manifest, stream, indent=2))
        return None

    def session_dir(self, point: Point, variant: str, index: int) -> Path:
        return self.directory / SESSIONS_FOLDER / self.point_part(point) / f"{variant}-{index}"

    def result_path(self, point: Point, variant: str, index: int) -> Path:
        return self.directory / RESULTS_FOLDER / self.point_part(point) / f"{variant}-{index}.json"

    def failure_path(self, point: Point, variant: str, index: int) -> Path:
        return self.directory / FAILURES_FOLDER / self.point_part(point) / f"{variant}-{index}.json"

    def save_result(self, point: Point, variant: str, index: int, summary: SessionSummary,
                    code_version: str) -> None:
        path = self.result_path(point, variant, index)
        path.parent.mkdir(parents=True, exist_ok=True)
        record = {"point": dict(point.values), "variant": variant, "index": index, "code_version": code_version,
                  "summary": summary.to_dict()}
        write_atomically(path, lambda stream: json.dump(record, stream, indent=2))
        self.failure_path(point, variant, index).unlink(missing_ok=True)

    def save_failure(self, point: Point, variant: str, index: int, attempts: int, error: str) -> None:
        path = self.failure_path(point, variant, index)
        path.parent.mkdir(parents=True, exist_ok=True)
        record = {"point": dict(point.values), "variant": variant, "index": index, "attempts": attempts,
                  "error": error}
        write_atomically(path, lambda stream: json.dump(record, stream, indent=2))

    def unfinished(self, points: list[Point], variants: list[str], sessions: int) -> list[tuple[Point, str, int]]:
        """(point, variant, session index) of each of the sweep's sessions that has no readable result
        yet (a damaged result file counts as not done: the session runs again), session index first:
        a sweep stopped halfway has every point and variant at the same depth."""
        return [(point, variant, index) for index in range(sessions) for point in points for variant in variants
                if self.result(point, variant, index) is None]

    def result(self, point: Point, variant: str, index: int) -> SessionSummary | None:
        """The finished session's summary; None if it has none, or its file is damaged."""
        record = _read_record(self.result_path(point, variant, index))
        finished = _finished(record) if record is not None else None
        return None if finished is None else finished.summary

    def finished(self) -> list["FinishedSession"]:
        """Every finished session in the folder (whatever its grid), in the order of their result
        files; a damaged file is left out (as `unfinished` counts it)."""
        records = [_read_record(path) for path in sorted((self.directory / RESULTS_FOLDER).glob(self.results_pattern))]
        return [session for record in records if record is not None and (session := _finished(record)) is not None]

    def failure(self, point: Point, variant: str, index: int) -> dict | None:
        return _read_record(self.failure_path(point, variant, index))


EVALUATION_MANIFEST = "evaluation.json"


class EvaluationFolder(SweepFolder):
    """An evaluation's folder (python -m tasks.evaluate --out): a sweep of one point, the point's
    level left out: DIR/evaluation.json, DIR/results/VARIANT-I.json, DIR/sessions/VARIANT-I/,
    DIR/failures/VARIANT-I.json, beside the figures (summary.json, curves.csv, curves.png)."""

    manifest_file = EVALUATION_MANIFEST
    noun, kind = "evaluation", "an evaluation"
    markers = (EVALUATION_MANIFEST, "curves.csv")
    restart = "Give another --out, the same settings to continue it, or --force to start it afresh"
    results_pattern = "*.json"

    def record_label(self, name: str) -> str:
        return f"variant {name.rsplit('/', 1)[-1]}"  # its one point needs no name

    def point_part(self, point: Point) -> str:
        if point.values:
            raise ValueError(f"an evaluation has one point, of no swept option, not {point.label}")
        return ""


MANIFEST_CORE = frozenset({"task", "variants", "sessions", "minutes", "grid"})
"""What every sweep.json holds: one without them is damaged, not another sweep."""


def _read_record(path: Path) -> dict[str, Any] | None:
    """The JSON object in `path`; None if the file is missing or is not one (cut short by a full
    disk, overwritten: the result or failure it held is as if never written)."""
    try:
        record = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    return record if isinstance(record, dict) else None


def _finished(record: dict[str, Any]) -> "FinishedSession | None":
    """The finished session a result record holds; None if the record is damaged."""
    try:
        return FinishedSession(Point(tuple(record["point"].items())), record["variant"],
                               record.get("code_version", ""), SessionSummary.from_dict(record["summary"]))
    except (KeyError, TypeError, ValueError, AttributeError):
        return None


@dataclass(frozen=True)
class FinishedSession:
    """One finished session of a sweep folder: its point, variant, the code it ran and its summary."""

    point: Point
    variant: str
    code_version: str
    summary: SessionSummary


@dataclass(frozen=True)
class Row:
    """The figures of one variant at one point of a sweep."""

    point: Point
    variant: str
    sessions: int
    """Sessions that finished."""
    failed: int
    record: VariantRecord | None
    """The variant's record at the point (None when no session finished)."""
    metric: Metric = COST
    """The task's metric (a return task's columns say final_return)."""

    @property
    def figure_name(self) -> str:
        return self.metric.name

    @property
    def figures(self) -> dict[str, Any] | None:
        """summary.json's entry of the variant at the point (None when no session finished)."""
        return None if self.record is None else record_entry(self.record)

    def final(self) -> Spread | None:
        """The final figures over the sessions, in the metric's own values."""
        return None if self.record is None else self.record.final_shown()


def sweep_rows(folder: SweepFolder, points: list[Point], variants: list[str], sessions: int) -> list[Row]:
    """Per point and variant, the evaluation's figures over the finished sessions."""
    rows = []
    for point in points:
        found: dict[str, list[SessionFigures]] = {variant: [] for variant in variants}
        failed = {variant: 0 for variant in variants}
        for variant in variants:
            for index in range(sessions):
                summary = folder.result(point, variant, index)
                if summary is None:
                    failed[variant] += folder.failure(point, variant, index) is not None
                    continue
                found[variant].append(SessionFigures.of(summary, *session_curve(
                    folder.session_dir(point, variant, index), summary.metric)))
        metric = next((s[0].metric for s in found.values() if s), COST)
        for variant in variants:
            rows.append(Row(point, variant, len(found[variant]), failed[variant],
                            variant_record(variant, found[variant]) if found[variant] else None, metric))
    return rows


def row_values(row: Row) -> dict[str, Any]:
    """A row as CSV cells: the point's options, the variant, and the figures."""
    values: dict[str, Any] = dict(row.point.values)
    final, name, record = row.final(), row.figure_name, row.record
    values.update({"variant": row.variant, "sessions": row.sessions, "failed": row.failed,
                   f"final_{name}_median": final and final.median, f"final_{name}_low": final and final.low,
                   f"final_{name}_high": final and final.high})
    if record is None:
        return values | {column: None for column in row_figures(row.metric)}
    speeds = Spread.of(record.minutes_to_95)
    values["minutes_to_95_median"] = speeds and speeds.median
    for factor in row.metric.effort_factors:
        values[f"teacher_minutes_to_{factor:g}x"] = effort_figures(record.effort[factor])["median"]
    values.update({"success_rate_median": record.success and record.success.median,
                   "frozen_fraction_median": record.summary_median("frozen_fraction", every="frozen_fraction"),
                   "unfreezes_median": record.summary_median("unfreezes", every="frozen_fraction"),
                   f"held_out_{name}_median": record.held_out_final and record.shown_median(record.held_out_final),
                   "realtime_factor_median": record.summary_median("realtime_factor")})
    return values


def row_figures(metric: Metric) -> list[str]:
    """sweep.csv's figure columns after the final's, in order."""
    return (["minutes_to_95_median"] + [f"teacher_minutes_to_{factor:g}x" for factor in metric.effort_factors]
            + ["success_rate_median", "frozen_fraction_median", "unfreezes_median",
               f"held_out_{metric.name}_median", "realtime_factor_median"])


def _cell(value: Any, digits: int = 4) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return "inf" if math.isinf(value) else f"{value:.{digits}f}"
    return str(value)


def write_csv(path: Path, rows: list[Row], commands: list[str]) -> None:
    """sweep.csv: one row per point and variant, with the command that reruns it alone."""
    table = [row_values(row) | {"command": command} for row, command in zip(rows, commands)]
    stream = io.StringIO()
    writer = csv.DictWriter(stream, fieldnames=list(table[0]))
    writer.writeheader()
    for values in table:
        writer.writerow({key: "" if value is None else value for key, value in values.items()})
    write_atomically(path, lambda out: out.write(stream.getvalue()))


def markdown_table(rows: list[Row]) -> str:
    """The sweep's table: point, variant, sessions, median final (central 60%), minutes to 95%,
    success (tasks that have it), time frozen (variants with an encoder), real-time factor."""
    table = [(row, row_values(row)) for row in rows]
    metric = rows[0].metric if rows else COST
    name, digits = metric.name, metric.digits
    has_success = any(values["success_rate_median"] is not None for _, values in table)
    has_freezing = any(values["frozen_fraction_median"] is not None for _, values in table)
    has_held_out = any(values[f"held_out_{name}_median"] is not None for _, values in table)
    header = ["point", "variant", "sessions", f"final {name}", "central 60%", "min to 95%"] + (
        ["success"] if has_success else []) + (["frozen"] if has_freezing else []) + (
        [f"held-out {name}"] if has_held_out else []) + ["realtime"]
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    for row, values in table:
        sessions = f"{row.sessions}" + (f" ({row.failed} failed)" if row.failed else "")
        final = row.final()
        band = "-" if final is None else f"{_cell(final.low, digits)}-{_cell(final.high, digits)}"
        cells = [row.point.label, row.variant, sessions, _cell(values[f"final_{name}_median"], digits), band,
                 _cell(values["minutes_to_95_median"], 1)]
        if has_success:
            cells.append(_cell(values["success_rate_median"], 2))
        if has_freezing:
            cells.append(_cell(values["frozen_fraction_median"], 2))
        if has_held_out:
            cells.append(_cell(values[f"held_out_{name}_median"], digits))
        cells.append(_cell(values["realtime_factor_median"], 1))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _as_number(value: str) -> float | None:
    try:
        return float(value)
    except ValueError:
        return None


def plot_option(path: Path, axis: GridAxis, folder: SweepFolder, points: list[Point], variants: list[str],
                sessions: int, task: str) -> None:
    """The final cost (or return) against one swept option's values, a line per variant (the median of every
    session at that value, whatever the other options) with a band over the central 60%."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    numbers = [_as_number(value) for value in axis.values]
    numeric = all(number is not None for number in numbers)
    xs = np.array(numbers if numeric else range(len(axis.values)), dtype=float)
    figure, plot = plt.subplots(figsize=(7, 4.5))
    metrics: set[str] = set()
    for variant in variants:
        medians, lows, highs = [], [], []
        for value in axis.values:
            finals = [final_value(summary) for point in points if dict(point.values)[axis.option] == value
                      for index in range(sessions)
                      if (summary := folder.result(point, variant, index)) is not None
                      and final_value(summary) is not None]
            metrics.update(summary.metric for point in points for index in range(sessions)
                           if (summary := folder.result(point, variant, index)) is not None)
            medians.append(np.median(finals) if finals else np.nan)
            lows.append(np.percentile(finals, 20) if finals else np.nan)
            highs.append(np.percentile(finals, 80) if finals else np.nan)
        plot.plot(xs, medians, marker="o", label=variant)
        plot.fill_between(xs, lows, highs, alpha=0.2)
    if not numeric:
        plot.set_xticks(xs, axis.values)
    plot.set_xlabel(f"--{axis.option}")
    name = metric_named(metrics.pop()).name if len(metrics) == 1 else COST.name
    plot.set_ylabel(f"final {name} (median; band: central 60%)")
    plot.set_title(f"{task}: final {name} against --{axis.option}", fontsize=10)
    plot.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


__all__ = ["EVALUATION_MANIFEST", "EvaluationFolder", "GridAxis", "Point", "RECORDS", "Row", "SweepFolder", "grid_points", "manifest_differences", "markdown_table",
           "record_differences",
           "plot_option", "row_values", "sweep_rows", "write_csv"]
