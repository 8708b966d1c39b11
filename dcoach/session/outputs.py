"""What a session leaves behind: summary.json, costs.csv and policy.pt, each written atomically."""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path
from typing import Any

from dcoach.session.loop import SessionRecord

SUMMARY_FILE = "summary.json"
COSTS_FILE = "costs.csv"
POLICY_FILE = "policy.pt"


def _replace_atomically(path: Path, write) -> None:
    temporary = path.with_name(path.name + ".tmp")
    with open(temporary, "w", newline="") as stream:
        write(stream)
    os.replace(temporary, path)


def write_summary(directory: Path, summary: dict[str, Any]) -> Path:
    """DIR/summary.json."""
    path = Path(directory) / SUMMARY_FILE
    _replace_atomically(path, lambda stream: json.dump(summary, stream, indent=2))
    return path


def write_costs(directory: Path, record: SessionRecord) -> Path:
    """DIR/costs.csv: one row a step with the simulated time [s], the cost and whether it was corrected."""
    path = Path(directory) / COSTS_FILE

    def write(stream) -> None:
        writer = csv.writer(stream)
        writer.writerow(["time_s", "cost", "corrected"])
        for time_s, cost, corrected in zip(record.time, record.cost, record.corrected):
            writer.writerow([f"{time_s:.3f}", f"{cost:.6f}", int(corrected)])

    _replace_atomically(path, write)
    return path
