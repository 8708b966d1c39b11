"""A study's published data (docs/data/STUDY/): everything its tables and figures are made from.

    python -m benchmarks.published STUDY_DIR --out docs/data/NAME

writes, from the finished sessions of the study's sweep folders:
- sessions.csv: a row a session: part, point, variant, seed, commit, task, preset, metric, minutes,
  its final, teacher and home levels in the task's metric, its final held-out figure, success
  rates, corrections, freezing, real-time factor;
- curves.csv: a row a session, curve and point: the taught curve (the teacher steering; every
  TAUGHT_SECONDS of teacher time, the mean cost over them, or the return of the last episode
  ended by then) and the held-out curve (the policy alone, where the session has one);
- settings.jsonl: a line a session: its resolved settings as its summary records them.
`read_study` reads them back as `PublishedSession` records, which the report's tables are made of.
"""

from __future__ import annotations

import argparse
import csv
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dcoach.evaluation.metrics import session_curve
from dcoach.evaluation.sweep import SweepFolder

SESSIONS_FILE, CURVES_FILE, SETTINGS_FILE = "sessions.csv", "curves.csv", "settings.jsonl"
SESSION_FIELDS = ("part", "point", "variant", "seed", "commit", "task", "preset", "metric", "minutes", "final",
                  "teacher", "home", "held_out", "success_rate", "teacher_success_rate", "held_out_success_rate",
                  "corrections", "frozen_fraction", "first_frozen_minutes", "unfreezes", "realtime_factor")
CURVE_FIELDS = ("part", "point", "variant", "seed", "curve", "minute", "value", "success_rate")
TAUGHT, HELD_OUT = "taught", "held_out"
"""The two curves: the one recorded while the teacher corrected, and the policy scored alone."""


@dataclass(frozen=True)
class PublishedSession:
    """One session of a published study: its figures, and its curves by minute of teacher time."""

    part: str
    point: str
    variant: str
    seed: int
    figures: dict[str, Any]
    """sessions.csv's row (numbers as floats, empty cells as None)."""
    taught: dict[float, float] = field(default_factory=dict)
    """Minute -> the taught curve's value (cost, or return)."""
    held_out: dict[float, float] = field(default_factory=dict)
    """Minute -> the policy alone's value (empty: no held-out curve)."""

    @property
    def metric(self) -> str:
        return self.figures["metric"]


TAUGHT_SECONDS = 10
"""The taught curve is published as means over this many seconds of teacher time (the claims'
30-second running mean is read from them; per second would be 6 MB for a study of 84 sessions)."""


def taught_points(session_dir: Path, metric: str) -> dict[float, float]:
    """A session's taught curve every TAUGHT_SECONDS of teacher time, by minute at the end of each
    stretch: the mean cost over it, or the return of the last episode that ended by its end (from
    the first stretch in which one has)."""
    seconds, values = session_curve(session_dir, metric)
    curve: dict[float, float] = {}
    if not len(seconds):
        return curve
    last = int(np.ceil(seconds[-1] - 1e-9))
    ends = list(range(TAUGHT_SECONDS, last + 1, TAUGHT_SECONDS))
    for end in ends if ends and ends[-1] == last else [*ends, last]:
        if metric == "return":
            reached = np.flatnonzero(seconds <= end)
            if len(reached):
                curve[round(end / 60.0, 6)] = float(values[reached[-1]])
        else:
            inside = (seconds > end - TAUGHT_SECONDS) & (seconds <= end)
            if np.any(inside):
                curve[round(end / 60.0, 6)] = float(np.mean(values[inside]))
    return curve


def _session_row(part: str, point: str, variant: str, commit: str, summary: dict[str, Any]) -> dict[str, Any]:
    metric = summary.get("metric", "cost")
    levels = ("final_return", "teacher_return", "home_return", "held_out_return") if metric == "return" else (
        "final_cost", "teacher_cost", "home_cost", "held_out_cost")
    settings = summary.get("settings") or {}
    return {"part": part, "point": point, "variant": variant, "seed": summary["seed"], "commit": commit,
            "task": summary["task"], "preset": summary.get("preset") or "", "metric": metric,
            "minutes": summary["minutes"], **dict(zip(("final", "teacher", "home", "held_out"),
                                                      (summary.get(name) for name in levels))),
            "success_rate": summary.get("success_rate"), "teacher_success_rate": summary.get("teacher_success_rate"),
            "held_out_success_rate": summary.get("held_out_success_rate"), "corrections": summary["corrections"],
            "frozen_fraction": summary.get("frozen_fraction"), "first_frozen_minutes": summary.get("first_frozen_minutes"),
            "unfreezes": summary.get("unfreezes"), "realtime_factor": summary.get("realtime_factor"),
            "_settings": settings}


def publish(folders: list[Path], out: Path) -> int:
    """Write sessions.csv, curves.csv and settings.jsonl in `out` from every finished session of the
    sweep folders `folders` (each a study's part, named by its folder). Returns the sessions written."""
    out.mkdir(parents=True, exist_ok=True)
    sessions, curves, settings = [], [], []
    for folder in folders:
        sweep = SweepFolder(folder)
        for finished in sweep.finished():
            summary = finished.summary.to_dict()
            point = finished.point.label
            row = _session_row(folder.name, point, finished.variant, finished.code_version, summary)
            settings.append({key: row[key] for key in ("part", "point", "variant", "seed", "commit")}
                            | {"settings": row.pop("_settings")})
            sessions.append(row)
            key = [folder.name, point, finished.variant, summary["seed"]]
            session_dir = Path(summary["session_dir"]) if summary.get("session_dir") else None
            if session_dir is not None and session_dir.is_dir():
                for minute, value in taught_points(session_dir, row["metric"]).items():
                    curves.append([*key, TAUGHT, f"{minute:.6g}", repr(value), ""])
            for held in summary.get("held_out_curve") or ():
                value = held["return"] if row["metric"] == "return" else held["cost"]
                curves.append([*key, HELD_OUT, f"{held['minute']:g}", repr(value),
                               "" if held["success_rate"] is None else repr(held["success_rate"])])
    with open(out / SESSIONS_FILE, "w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=SESSION_FIELDS)
        writer.writeheader()
        writer.writerows({name: "" if row[name] is None else row[name] for name in SESSION_FIELDS} for row in sessions)
    with open(out / CURVES_FILE, "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(CURVE_FIELDS)
        writer.writerows(curves)
    with open(out / SETTINGS_FILE, "w") as stream:
        stream.writelines(json.dumps(line, sort_keys=True) + "\n" for line in settings)
    return len(sessions)


def _number(text: str) -> Any:
    if text == "":
        return None
    try:
        return float(text)
    except ValueError:
        return text


def read_study(directory: Path) -> list[PublishedSession]:
    """A published study's sessions with their curves, in the order of sessions.csv."""
    with open(directory / SESSIONS_FILE, newline="") as stream:
        rows = list(csv.DictReader(stream))
    sessions = {(row["part"], row["point"], row["variant"], int(row["seed"])):
                PublishedSession(row["part"], row["point"], row["variant"], int(row["seed"]),
                                 {name: (value if name in ("part", "point", "variant", "commit", "task", "preset",
                                                           "metric") else _number(value))
                                  for name, value in row.items()})
                for row in rows}
    with open(directory / CURVES_FILE, newline="") as stream:
        for row in csv.DictReader(stream):
            session = sessions[(row["part"], row["point"], row["variant"], int(row["seed"]))]
            curve = session.taught if row["curve"] == TAUGHT else session.held_out
            curve[float(row["minute"])] = float(row["value"])
    return list(sessions.values())


FINALS_FIGURES = ("corrections", "frozen_fraction", "first_frozen_minutes", "unfreezes", "realtime_factor")
"""What a finals-only file (docs/data/studies-2026-12-16*.csv) gives beside the levels, where it has the column."""


def read_finals(path: Path) -> list[PublishedSession]:
    """A study published before its curves were (one row a session, finals only: `code`, final_cost or
    final_return, held_out_*, teacher_*, ...), as sessions with the figures' names of sessions.csv and
    no curves; a study column, where the file has one, is kept as figures["study"]."""
    with open(path, newline="") as stream:
        rows = list(csv.DictReader(stream))
    sessions = []
    for row in rows:
        metric = "return" if row.get("final_return") or row.get("teacher_return") else "cost"
        figures: dict[str, Any] = {"study": row.get("study", ""), "commit": row["code"], "metric": metric,
                                   "home": None}
        figures |= {name: _number(row.get(f"{name}_{metric}", "")) for name in ("final", "teacher", "held_out")}
        figures |= {name: _number(row.get(name, "")) for name in FINALS_FIGURES}
        sessions.append(PublishedSession(row["part"], row["point"], row["variant"], int(row["seed"]), figures))
    return sessions


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.published",
                                     description="Publish a study's finished sessions as docs/data files.")
    parser.add_argument("study", type=Path, help="the study's folder (one sweep folder per part)")
    parser.add_argument("--out", type=Path, required=True, help="the published folder (docs/data/NAME)")
    parser.add_argument("--parts", nargs="+", metavar="NAME",
                        help="publish only these parts (default: every part; a part still running is better left out)")
    args = parser.parse_args(argv)
    folders = sorted(path for path in args.study.iterdir() if (path / "sweep.json").is_file()) \
        if args.study.is_dir() else []
    if not folders:
        parser.error(f"{args.study} holds no sweep folder (a study's DIR, with one folder per part)")
    unknown = sorted(set(args.parts or ()) - {folder.name for folder in folders})
    if unknown:
        parser.error(f"--parts {' '.join(unknown)}: not a part of {args.study}; its parts: "
                     f"{', '.join(folder.name for folder in folders)}")
    folders = [folder for folder in folders if args.parts is None or folder.name in args.parts]
    count = publish(folders, args.out)
    print(f"wrote {count} sessions to {args.out}/ ({SESSIONS_FILE}, {CURVES_FILE}, {SETTINGS_FILE})")


if __name__ == "__main__":
    main()
