"""The tuned default's study: its plan and its table, which the docs hold as generated from the
published sessions file."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from benchmarks import default_study

ROOT = Path(__file__).resolve().parents[1]
PUBLISHED = ROOT / "docs" / "data" / "default-study-2026-12-18.csv"


def test_the_plan_checks_the_default_on_seeds_that_chose_nothing():
    parts = {part.name: part for part in default_study.plan()}
    chosen_on = {part.seed for name, part in parts.items() if name.startswith("tuned-freezing")}
    check = parts[f"default-s{default_study.CHECK_SEED}"]
    assert check.seed not in chosen_on and check.grid == () and set(check.variants) == {"A", "B"}
    assert parts[f"previous-default-s{default_study.CHECK_SEED}"].seed == check.seed  # side by side
    assert all("--held-out-episodes" in part.options for part in parts.values())  # the policy scored alone


def test_the_table_gives_medians_and_means_of_per_session_ratios(tmp_path):
    path = tmp_path / "sessions.csv"
    with open(path, "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(["part", "point", "variant", "seed", "code", "final_cost", "held_out_cost", "teacher_cost",
                         "frozen_fraction", "first_frozen_minutes"])
        for seed, (final, held_out) in enumerate([(0.02, 0.03), (0.01, 0.02), (0.04, 0.05)]):
            writer.writerow(["p", "", "A", seed, "c", final, held_out, 0.01, 0.5, 3.0])
    row = default_study.table(path).splitlines()[2]
    assert row.startswith("| p | defaults | A | 3 | 3.00 [") and "/ 3.33 [" in row  # held out: 2, 3, 5
    assert "| 2.00 [" in row and "| 50% | 3.0 |" in row
    low, high = default_study.bootstrap_interval(np.array([2.0, 3.0, 5.0]), np.median)
    assert 2.0 <= low <= 3.0 <= high <= 5.0


def test_the_docs_hold_the_table_of_the_published_sessions():
    assert default_study.table(PUBLISHED) in (ROOT / "docs" / "results" / "tuned-default.md").read_text()
