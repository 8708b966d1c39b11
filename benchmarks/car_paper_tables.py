"""The correction-rate tables of the paper's set-up on Car Racing, from a published
`benchmarks.car_paper_study` (docs/data/car-paper-*): the policy alone at each rate point, and the
claims judged at each (the same rules as `benchmarks.claims_table.claims_by_teacher_table`, which
judges them for each teacher and preset).

Both tables read the policy alone (the held-out curve, every 2 minutes of teacher time) and set
each rate point beside the paper's set-up on the same seeds (the first 7 of its first seed set).
"""

from __future__ import annotations

from pathlib import Path

from benchmarks.claims_table import records_by_group, verdict_rows
from benchmarks.published import PublishedSession, read_study
from dcoach.evaluation.spread import Spread

CAR_PAPER_DATA = "car-paper-2026-12-25"
"""The published parts of `benchmarks.car_paper_study` the car's page reads (`benchmarks.published --parts`)."""
PAPER_PART = "car-paper-policy"
"""The start of the names of the paper set-up's parts, one a seed set."""
RATE_BASE, RATE_SEEDS = f"{PAPER_PART}-s0", 7
"""The paper's set-up's sessions that the rate points are compared with: those of the seeds they share."""
BASE_LABEL = "the paper's (alpha 0.6, tau 1.5e-05, 20.5 steps a second)"
MINUTES = (10.0, 20.0)
"""The held-out curve's minutes the rate table shows (claim 2 asks about the policy after minute 10)."""


def _at(session: PublishedSession, minute: float) -> float | None:
    """The held-out curve's value at `minute` (None: the curve has no point within a second of it)."""
    near = [value for at, value in session.held_out.items() if abs(at - minute) < 1 / 60]
    return near[0] if near else None


def _spread(values: list[float | None], spec: str = "{:.0f}") -> str:
    spread = Spread.of(values)
    if spread is None:
        return "-"
    mean, median = (spec.format(value) for value in (spread.mean, spread.median))
    return (f"{mean} [{spec.format(spread.mean_interval[0])}, {spec.format(spread.mean_interval[1])}]; median {median} "
            f"[{spec.format(spread.median_interval[0])}, {spec.format(spread.median_interval[1])}]")


def rate_points(sessions: list[PublishedSession]) -> dict[str, list[PublishedSession]]:
    """Each setting of the rate study (the paper's first) -> its sessions."""
    points: dict[str, list[PublishedSession]] = {BASE_LABEL: [s for s in sessions if s.part == RATE_BASE
                                                              and s.seed < RATE_SEEDS]}
    for session in sessions:
        if session.part.startswith("car-rate-"):
            label = " ".join(item.replace("=", " ") for item in session.point.split() if item != "preset=paper")
            points.setdefault(label, []).append(session)
    return {label: chosen for label, chosen in points.items() if chosen}


def correction_rate_table(data: Path, folder: str) -> str:
    """A row a rate point and variant: its sessions, corrections, the policy alone's return at
    minutes 10 and 20 and its change between them (mean and median with 95% bootstrap intervals)."""
    lines = ["| setting | variant | sessions | corrections, median | held out at minute 10 | held out at minute 20 "
             "| change after minute 10 |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for label, sessions in rate_points(read_study(data / folder)).items():
        for variant in sorted({session.variant for session in sessions}):
            chosen = [session for session in sessions if session.variant == variant]
            at = {minute: [_at(session, minute) for session in chosen] for minute in MINUTES}
            change = [None if None in pair else pair[1] - pair[0] for pair in zip(*at.values())]
            corrections = Spread.of([session.figures["corrections"] for session in chosen])
            lines.append(f"| {label} | {variant} | {len(chosen)} | {corrections.median:.0f} | {_spread(at[10.0])} "
                         f"| {_spread(at[20.0])} | {_spread(change)} |")
    return "\n".join(lines) + f"\n\nData: [docs/data/{folder}](data/{folder}/).\n"


def rate_claims_table(data: Path, folder: str) -> str:
    """Each claim at each rate point, judged on its sessions as the paper's set-up's are (7 a
    variant, the paper's set-up by its sessions of the same seeds)."""
    lines = ["| claim | setting | sessions | verdict | curve | statistic | figures |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for label, sessions in rate_points(read_study(data / folder)).items():
        lines += verdict_rows(records_by_group(sessions, lambda session: (label,))[label,], (label,))
    return "\n".join(lines) + f"\n\nData: [docs/data/{folder}](data/{folder}/).\n"
