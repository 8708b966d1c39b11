"""The paper's claims as a table of verdicts, from a published claims study (docs/data/claims-*).

Each published session is turned back into the evaluation's `SessionFigures` (its levels, its
taught curve every `benchmarks.published.TAUGHT_SECONDS`, its held-out curve), the sessions of a
task, preset and variant into a `VariantRecord`, and `dcoach.evaluation.claims.claims` judges them:
the same code that judges a study's sweep folders (`python -m tasks.ablation`).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable
from pathlib import Path

import numpy as np

from benchmarks.published import PublishedSession, read_study
from dcoach.evaluation.claims import HELD_OUT, Verdict, claims
from dcoach.evaluation.variant_figures import SessionFigures, VariantRecord, variant_record
from dcoach.session.summary import SessionSummary

CLAIMS_DATA = ("claims-2026-12-18", "claims-2026-12-24")
"""The published parts of the claims study (benchmarks/claims_study.py) the summary's table reads:
a folder a publication, each holding the parts finished by then (`benchmarks.published --parts`)."""
TEACHER = "the state-based expert (sim)"
"""Who taught the claims study's sessions."""
NO_PRESET = "none (DDPG learns from the reward)"
"""The preset column of a group with no preset: DDPG's, which takes neither preset."""
NO_TEACHER = "none (DDPG learns from the reward)"
"""The teacher column of DDPG's group."""
VARIANT_LABELS = {"ddpg": "DDPG"}


def published_summary(session: PublishedSession) -> SessionSummary:
    """The session's summary as far as the claims read it, from its published row and curve."""
    row, metric = session.figures, session.metric
    levels = dict(zip((f"final_{metric}", f"teacher_{metric}", f"home_{metric}", f"held_out_{metric}"),
                      (row["final"], row["teacher"], row["home"], row["held_out"])))
    curve = [{"minute": minute, "episodes": None, "cost": value if metric == "cost" else None,
              "return": value if metric == "return" else None, "success_rate": None}
             for minute, value in sorted(session.held_out.items())]
    values = {"task": row["task"], "variant": session.variant, "seed": session.seed, "minutes": row["minutes"],
              "steps": 0, "corrections": int(row["corrections"]), "wall_s": 0.0,
              "realtime_factor": row["realtime_factor"], "preset": row["preset"] or None,
              "frozen_fraction": row["frozen_fraction"], "first_frozen_minutes": row["first_frozen_minutes"],
              "unfreezes": None if row["unfreezes"] is None else int(row["unfreezes"]),
              "held_out_curve": curve or None, **levels}
    if metric == "return":
        values["metric"] = "return"
    if row["success_rate"] is not None:
        values.update(episodes_scored=0, success_rate=row["success_rate"],
                      teacher_success_rate=row["teacher_success_rate"], mean_success_seconds=None,
                      teacher_mean_success_seconds=None)
    return SessionSummary.from_dict(values)


def session_figures(session: PublishedSession) -> SessionFigures:
    minutes = np.array(sorted(session.taught))
    return SessionFigures.of(published_summary(session), 60.0 * minutes,
                             np.array([session.taught[minute] for minute in minutes]))


def task_and_preset(session: PublishedSession) -> tuple[str, str]:
    """The claims study's groups: one a task and preset (DDPG's preset is empty)."""
    return session.figures["task"], session.figures["preset"]


def records_by_group(sessions: list[PublishedSession],
                     group_of: Callable[[PublishedSession], tuple[str, ...] | None] = task_and_preset,
                     ) -> dict[tuple[str, ...], dict[str, VariantRecord]]:
    """group -> variant -> its record over the published sessions; `group_of` names a session's
    group (None: the session is in none)."""
    groups: dict[tuple[str, ...], dict[str, list[SessionFigures]]] = defaultdict(lambda: defaultdict(list))
    for session in sessions:
        group = group_of(session)
        if group is not None:
            groups[group][session.variant].append(session_figures(session))
    return {key: {variant: variant_record(variant, figures) for variant, figures in variants.items()}
            for key, variants in groups.items()}


def verdict_rows(records: dict[str, VariantRecord], cells: tuple[str, ...]) -> list[str]:
    """The table's rows of one group: each claim its records speak to, after the group's `cells`
    (its task, preset, ...), with the sessions a variant, the verdict, the curve and statistic it
    read and the figures behind it."""
    counts = ", ".join(f"{VARIANT_LABELS.get(name, name)} {record.count}" for name, record in sorted(records.items()))
    rows = []
    for verdict in claims(records):
        curve = "held out (policy alone)" if verdict.curve == HELD_OUT else "taught"
        rows.append(f"| {verdict.claim}: {verdict.title} | {' | '.join(cells)} | {counts} | **{verdict.outcome}** "
                    f"| {curve} | {verdict.statistic} | {_figure(verdict)} |")
    return rows


def _figure(verdict: Verdict) -> str:
    """The lines behind a verdict that carry its comparison (the paper's comparison and the
    per-variant spreads are in the claims report of the study's folders)."""
    keys = {1: ("Car Racing", "C's share", "mean C - mean A / 2", "disagree"), 2: ("mean B - mean A", "unlearning ratio", "sessions dip"),
            3: ("the teacher's", "of the way"), 4: ("gain", "span")}[verdict.claim]
    lines = [line for line in verdict.details if any(key in line for key in keys)]
    return "; ".join(lines or verdict.details[-1:]).replace("|", "/")


PART_TEACHERS = {"car-paper-policy": "the shipped image policy", "car-paper-expert": "the state-based expert",
                 "car-tuned-expert": "the state-based expert", "car-ddpg-curve": NO_TEACHER,
                 "duckie-s0": "the state-based expert", "duckie-basic": "the state-based expert",
                 "duckie-ddpg": NO_TEACHER, "duckie-policy": "the shipped image policy"}
"""The teacher-grouped studies' parts (the car's paper set-up, Duckie Racing), each by the start of
its name, and who taught its sessions; a part named by none (the car's rate points, which move a
setting away from the paper's) is in no group."""


def teacher_group(session: PublishedSession) -> tuple[str, str, str] | None:
    """A session's group in a teacher-grouped study: (task, who taught it, preset); None for none."""
    for start, teacher in PART_TEACHERS.items():
        if session.part.startswith(start):
            return session.figures["task"], teacher, session.figures["preset"] or NO_PRESET
    return None


def claims_by_teacher_table(data: Path, folder: str) -> str:
    """Each claim for each task, teacher and preset of the published study in data/folder."""
    lines = ["| claim | task | teacher | preset | sessions | verdict | curve | statistic | figures |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for group, records in sorted(records_by_group(read_study(data / folder), teacher_group).items()):
        lines += verdict_rows(records, group)
    return "\n".join(lines) + f"\n\nData: [docs/data/{folder}](data/{folder}/).\n"


def claims_sessions(data: Path) -> list[PublishedSession]:
    """Every published session of the claims study: those of each folder of CLAIMS_DATA in `data`."""
    return [session for folder in CLAIMS_DATA for session in read_study(data / folder)]


def claims_table(data: Path) -> str:
    """The summary page's table: each claim on each task and preset of the claims study, its
    verdict, the curve and statistic it read and the figures behind it."""
    sessions = claims_sessions(data)
    lines = ["| claim | task | preset | sessions | verdict | curve | statistic | figures |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    # each task's presets, then its DDPG (no preset)
    groups = sorted(records_by_group(sessions).items(), key=lambda item: (item[0][0], not item[0][1], item[0][1]))
    for (task, preset), records in groups:
        lines += verdict_rows(records, (task, preset or NO_PRESET))
    links = ", ".join(f"[docs/data/{folder}](data/{folder}/)" for folder in CLAIMS_DATA)
    return "\n".join(lines) + f"\n\nTeacher: {TEACHER}; data: {links}.\n"
