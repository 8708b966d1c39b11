"""A published study written by hand, in docs/data's form (benchmarks.published), for the table tests."""

import csv
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from benchmarks.published import CURVE_FIELDS, SESSION_FIELDS


@dataclass
class Written:
    """One session of the study: its sessions.csv cells and its curves (minute -> value)."""

    row: dict
    held_out: dict[float, float] = field(default_factory=dict)
    taught: dict[float, float] = field(default_factory=dict)


def write_published(folder: Path, sessions: Iterable[Written]) -> None:
    """sessions.csv and curves.csv in `folder` (made), a row a session and a row a curve's point."""
    folder.mkdir(parents=True)
    with open(folder / "sessions.csv", "w", newline="") as rows_file, \
            open(folder / "curves.csv", "w", newline="") as curves_file:
        rows, points = csv.DictWriter(rows_file, fieldnames=SESSION_FIELDS), csv.writer(curves_file)
        rows.writeheader()
        points.writerow(CURVE_FIELDS)
        for session in sessions:
            rows.writerow({name: "" for name in SESSION_FIELDS} | session.row)
            key = [session.row[name] for name in ("part", "point", "variant", "seed")]
            for curve, values in (("taught", session.taught), ("held_out", session.held_out)):
                points.writerows([*key, curve, f"{minute:.6g}", value, ""] for minute, value in values.items())
