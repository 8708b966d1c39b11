"""The docs' result tables: their arithmetic on a hand-made finals file, checked against figures
worked out by hand."""

from __future__ import annotations

import csv
import re

import pytest

from benchmarks import report
from benchmarks.published_tables import ABLATION, part_table, read_published

FIELDS = ("part", "point", "variant", "seed", "code", "final_cost", "final_return", "held_out_cost", "held_out_return",
          "teacher_cost", "teacher_return", "corrections", "frozen_fraction", "first_frozen_minutes", "unfreezes",
          "realtime_factor")


def write_finals(path, rows):
    with open(path, "w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=FIELDS)
        writer.writeheader()
        writer.writerows({name: row.get(name, "") for name in FIELDS} for row in rows)


def test_a_part_s_table_gives_median_and_mean_of_per_session_ratios_with_their_intervals(tmp_path):
    rows = [{"part": "p", "point": "preset=tuned", "variant": "A", "seed": seed, "code": "c", "final_cost": final,
             "teacher_cost": 0.01, "frozen_fraction": frozen, "first_frozen_minutes": first, "unfreezes": unfreezes,
             "realtime_factor": 10.0}
            for seed, (final, frozen, first, unfreezes) in enumerate([(0.01, 0.2, 3.0, 4), (0.02, 0.5, 1.0, 8),
                                                                     (0.04, 0.9, 2.0, 30)])]
    rows.append({"part": "p", "point": "preset=tuned", "variant": "B", "seed": 0, "code": "c", "final_cost": 0.03,
                 "teacher_cost": 0.01, "frozen_fraction": 0.0, "realtime_factor": 8.0})
    write_finals(tmp_path / ABLATION, rows)
    lines = part_table(("p",))(tmp_path).splitlines()
    assert len(lines) == 4
    # ratios 1, 2, 4: median 2, mean 7/3; a resample's median is 1 (or 4) when two of its three are:
    # 7 of 27 each, so both 95% intervals reach 1 and 4.
    assert lines[2] == "| tuned | A | 3 | 2.00 [1.00-4.00] / 2.33 [1.00-4.00] | 0.0200 | 50% (20%-90%) | 2.0 | 8 | x10.0 |"
    assert lines[3] == "| tuned | B | 1 | 3.00 [3.00-3.00] / 3.00 [3.00-3.00] | 0.0300 | 0% | - | - | x8.0 |"


def test_finals_of_a_return_task_are_read_as_returns(tmp_path):
    write_finals(tmp_path / "car.csv", [{"part": "car", "point": "preset=paper", "variant": "C", "seed": 3, "code": "c",
                                         "final_return": 800.0, "held_out_return": 700.0, "teacher_return": 900.0}])
    (session,) = read_published(tmp_path / "car.csv")
    assert session.metric == "return" and session.seed == 3
    assert (session.figures["final"], session.figures["held_out"], session.figures["teacher"]) == (800.0, 700.0, 900.0)


def test_a_row_without_published_sessions_is_refused(tmp_path):
    write_finals(tmp_path / ABLATION, [])
    with pytest.raises(LookupError, match="no published session"):
        report.TABLES["ablation-freezing"](tmp_path)


def test_every_generator_fills_a_block_of_the_docs():
    used = {name for page in report.pages(report.DOCS)
            for name in re.findall(r"<!-- generated: ([\w.-]+) -->", page.read_text())}
    assert used == set(report.TABLES)
