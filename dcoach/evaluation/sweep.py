"""A sweep's folder: its manifest (what it asks for), its points' results and failures kept one
file a session (so a sweep resumes), and what differs between a folder and a request. The grid is
`dcoach.evaluation.grid`, the figures `dcoach.evaluation.sweep_table`.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dcoach.atomic_files import write_atomically
from dcoach.errors import ConfigError, FolderError
from dcoach.evaluation.grid import Point
from dcoach.folders import refuse_kind
from dcoach.session.summary import SessionSummary

MANIFEST_FILE = "sweep.json"
RESULTS_FOLDER = "results"
SESSIONS_FOLDER = "sessions"
FAILURES_FOLDER = "failures"


MANIFEST_DEFAULTS: dict[str, Any] = {"teacher": "sim"}
"""What a manifest written before a key existed meant by it."""


RECORDS = "records"
"""The manifest's key of each point's and variant's session record (`SessionSettings.comparable`),
by 'POINT/VARIANT'; a folder made before it existed has none."""


def manifest_differences(saved: dict[str, Any], asked: dict[str, Any],
                         label: Callable[[str], str] = str, legacy: Mapping[str, dict] | None = None) -> list[str]:
    """What differs between a sweep folder's manifest and the sweep asked for (the code version may).
    Where both hold their sessions' records, the records are compared, setting by setting, and
    the session options that made them are not (two spellings of the same settings agree);
    `label` names a record's 'POINT/VARIANT' in the message; `legacy` (`record_differences`)
    what a setting that the folder's records lack meant for their sessions."""
    saved, asked = {**MANIFEST_DEFAULTS, **saved}, {**MANIFEST_DEFAULTS, **asked}
    by_records = RECORDS in saved and RECORDS in asked
    ignored = {"code_version", RECORDS} | ({"session_options"} if by_records else set())
    keys = sorted((set(saved) | set(asked)) - ignored)
    differences = [f"{key}: the folder has {saved.get(key)!r}, this command {asked.get(key)!r}" for key in keys
                   if saved.get(key) != asked.get(key)]
    if by_records:
        differences += record_differences(saved[RECORDS], json.loads(json.dumps(asked[RECORDS])), label,
                                          json.loads(json.dumps(legacy or {})))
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
                       label: Callable[[str], str] = str, legacy: Mapping[str, dict] | None = None) -> list[str]:
    """Each setting that differs between the records of the same point and variant, as
    'POINT/VARIANT agent.ae_threshold: the folder has 0.005, this command 0.007' (`label`
    names the 'POINT/VARIANT'). A setting the folder's record lacks was added since its sessions
    ran, as the code did before it existed: it compares as `legacy`'s record of the same name has it
    (the record of no user setting, each setting at its legacy value; without one, as missing)."""
    differences = []
    for name in sorted(set(saved) & set(asked)):
        had, wants = {**_flat((legacy or {}).get(name, {})), **_flat(saved[name])}, _flat(asked[name])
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

    def open(self, manifest: dict[str, Any], legacy: Mapping[str, dict] | None = None) -> int | None:
        """Start the sweep in the folder, or continue the one there, or grow it by more sessions a
        variant (session i keeps its seed, so the finished ones stay valid). Returns the session
        count the folder had when it grows, else None. A different sweep, or fewer sessions, is
        refused (ConfigError naming what differs); `legacy`: each record with no user setting,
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
                                               self.record_label, legacy)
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


__all__ = ["EVALUATION_MANIFEST", "EvaluationFolder", "FinishedSession", "RECORDS", "SweepFolder",
           "manifest_differences", "record_differences"]
