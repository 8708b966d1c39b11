"""What a session leaves behind: summary.json, costs.csv and policy.pt, each written atomically."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

from dcoach.atomic_files import write_atomically
from dcoach.session.record import SessionRecord

SUMMARY_FILE = "summary.json"
COSTS_FILE = "costs.csv"
POLICY_FILE = "policy.pt"


def write_summary(directory: Path, summary: dict[str, Any]) -> Path:
    """DIR/summary.json."""
    path = Path(directory) / SUMMARY_FILE
    write_atomically(path, lambda stream: json.dump(summary, stream, indent=2))
    return path


def write_costs(directory: Path, record: SessionRecord) -> Path:
    """DIR/costs.csv: one row a step with the simulated time [s], the cost, whether it was corrected,
    whether it was a demonstration step (basic D-COACH's opening, where the teacher acted), and
    whether the encoder was frozen after the step."""
    path = Path(directory) / COSTS_FILE

    def write(stream) -> None:
        writer = csv.writer(stream)
        writer.writerow(["time_s", "cost", "corrected", "demonstration", "frozen"])
        for time_s, cost, corrected, demonstration, frozen in zip(record.time, record.cost, record.corrected,
                                                                  record.demonstration, record.frozen):
            writer.writerow([f"{time_s:.3f}", f"{cost:.6f}", int(corrected), int(demonstration), int(frozen)])

    write_atomically(path, write)
    return path
