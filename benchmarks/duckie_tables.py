"""Duckie Racing's study as a table (docs/duckie.md), from its published parts (docs/data/duckie-*).

A row is a part's preset and variant with who taught it. Its figures are the policy's alone, read
off each session's held-out curve (10 episodes every 4 minutes of teacher time): the held-out return
over the session's teacher's (the expert's return on the session's last taught episodes) at the
methods table's minutes, how many sessions reach issue 34's target at the end, the minutes to
claim 3's levels, and the freezing and speed of the sessions. The claims on the same sessions are
`benchmarks.claims_table.claims_by_teacher_table`'s.
"""

from __future__ import annotations

from pathlib import Path

from benchmarks.claims_table import teacher_group
from benchmarks.methods_table import held_out_columns, held_out_over_teacher
from benchmarks.published import read_study
from benchmarks.published_tables import FROZEN, REALTIME, SESSIONS, Column, at_least, groups, markdown, setting
from dcoach.scoring import metric_named

DUCKIE_DATA = "duckie-2026-12-25"
"""The published parts of the Duckie Racing study (benchmarks/duckie_study.py)."""
TARGET, END = 0.6, 20.0
"""Issue 34's target: the policy alone's return at least this share of the expert's at minute END."""


def duckie_table(data: Path) -> str:
    """Each published part's preset and variant: the policy alone against the expert over time."""
    sessions = read_study(data / DUCKIE_DATA)
    columns = [SESSIONS, *held_out_columns(metric_named("return")),
               Column(f"at least {TARGET:g} of the expert's at {END:g} min", at_least(held_out_over_teacher(END), TARGET)),
               FROZEN, REALTIME]
    rows = []
    for _, point, variant, members in groups(sessions, list(dict.fromkeys(session.part for session in sessions))):
        group = teacher_group(members[0])
        rows.append(((group[1] if group else "-", setting(point, "preset", "none"), variant), members))
    return markdown(("teacher", "preset", "variant"), rows, columns) + \
        f"\nData: [docs/data/{DUCKIE_DATA}](data/{DUCKIE_DATA}/).\n"
