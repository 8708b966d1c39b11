"""What a session leaves behind: summary.json, costs.csv (rewards.csv for a task scored by its
return) and policy.pt, each written atomically."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

from dcoach.atomic_files import write_atomically
from dcoach.scoring import metric_named
from dcoach.session.record import SessionRecord

SUMMARY_FILE = "summary.json"
COSTS_FILE = "costs.csv"
REWARDS_FILE = "rewards.csv"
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


def steps_file(metric: str) -> str:
    """The per-step file of a task of `metric`: costs.csv ('cost'), rewards.csv ('return')."""
    return metric_named(metric).steps_file


def write_rewards(directory: Path, record: SessionRecord) -> Path:
    """DIR/rewards.csv, for a task scored by its return: one row a step with the simulated time
    [s], the reward, the episode, whether the episode ended with the step, whether it was
    corrected, a demonstration step, and whether the encoder was frozen after it."""
    path = Path(directory) / REWARDS_FILE
    ends = {(episode, end_time) for episode, end_time, _, _ in record.episode_ends}

    def write(stream) -> None:
        writer = csv.writer(stream)
        writer.writerow(["time_s", "reward", "episode", "episode_end", "corrected", "demonstration", "frozen"])
        for time_s, reward, episode, corrected, demonstration, frozen in zip(
                record.time, record.reward, record.episode, record.corrected, record.demonstration, record.frozen):
            writer.writerow([f"{time_s:.3f}", f"{reward:.6f}", episode, int((episode, time_s) in ends),
                             int(corrected), int(demonstration), int(frozen)])

    write_atomically(path, write)
    return path


def write_steps(directory: Path, record: SessionRecord, metric: str = "cost") -> Path:
    """The per-step file of a task of `metric` (`steps_file`)."""
    return write_rewards(directory, record) if metric == "return" else write_costs(directory, record)
