"""The result tables of docs/results and docs/car-racing.md, made from the studies published in docs/data.

Each table is a function of the published data folder that `benchmarks.report` calls for its
generated block (`TABLES`). A row is a group of sessions (a part's point and variant, or a hand-picked
set); a cell is a figure over them: per session first (a final cost, or its ratio to the same
session's teacher), then over the sessions: median and mean, each with its 95% bootstrap interval
(`spread`), or a median with the sessions' range, or every session's value. A figure the data does
not hold is not computed here: its table leaves it out.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable, Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from benchmarks.published import PublishedSession, read_finals
from dcoach.evaluation.spread import bootstrap_interval

Sessions = Sequence[PublishedSession]
Figure = Callable[[PublishedSession], "float | None"]
"""One number of one session (None: the session has none)."""
ABLATION = "studies-2026-12-16-car-ablation.csv"
"""The ablation's and the car study's sessions (finals only), the parts that ran on the machine that kept them."""
TEACHERS = "studies-2026-12-16.csv"
"""The teacher study's sessions (finals only; its `study` column `teachers`), and the car's first three seeds."""


@cache
def read_published(path: Path) -> tuple[PublishedSession, ...]:
    """The sessions of a finals-only file of docs/data (read once a path)."""
    return tuple(read_finals(path))


def figure(name: str) -> Figure:
    """The session's figure `name` of sessions.csv (final, held_out, frozen_fraction, ...)."""
    return lambda session: session.figures.get(name)


def over_teacher(name: str) -> Figure:
    """The session's figure `name` over its teacher's on the same episodes (cost or return)."""
    def ratio(session: PublishedSession) -> float | None:
        value, teacher = session.figures.get(name), session.figures.get("teacher")
        return None if value is None or not teacher else value / teacher
    return ratio


def over_same_seed(name: str, reference: Sessions) -> Figure:
    """The session's figure `name` over that of the session of the same seed in `reference`."""
    by_seed = {session.seed: session.figures.get(name) for session in reference}

    def ratio(session: PublishedSession) -> float | None:
        value, base = session.figures.get(name), by_seed.get(session.seed)
        return None if value is None or not base else value / base
    return ratio


def values(sessions: Sessions, of: Figure) -> np.ndarray:
    """`of` for each session that has it, shape (n,)."""
    return np.array([value for value in map(of, sessions) if value is not None], dtype=float)


Cell = Callable[[Sessions], str]


def _span(low: float, high: float, form: str) -> str:
    """'low-high', or 'low to high' where a minus sign would make the dash ambiguous."""
    return f"{form.format(low)}{' to ' if low < 0 else '-'}{form.format(high)}"


def spread(of: Figure, form: str = "{:.2f}") -> Cell:
    """'median [95% interval] / mean [95% interval]' over the sessions."""
    def cell(sessions: Sessions) -> str:
        numbers = values(sessions, of)
        if not len(numbers):
            return "-"
        return " / ".join(f"{form.format(statistic(numbers))} [{_span(*bootstrap_interval(numbers, statistic), form)}]"
                          for statistic in (np.median, np.mean))
    return cell


def median_range(of: Figure, form: str = "{:.1f}") -> Cell:
    """'median (least-most)' over the sessions ('median' alone where they agree)."""
    def cell(sessions: Sessions) -> str:
        numbers = values(sessions, of)
        if not len(numbers):
            return "-"
        agree = form.format(numbers.min()) == form.format(numbers.max())
        return form.format(np.median(numbers)) + ("" if agree else f" ({_span(numbers.min(), numbers.max(), form)})")
    return cell


def median(of: Figure, form: str = "{:.1f}") -> Cell:
    """The median over the sessions."""
    def cell(sessions: Sessions) -> str:
        numbers = values(sessions, of)
        return form.format(np.median(numbers)) if len(numbers) else "-"
    return cell


def by_session(of: Figure, form: str = "{:.3f}") -> Cell:
    """Every session's value, smallest first."""
    def cell(sessions: Sessions) -> str:
        return " ".join(form.format(value) for value in sorted(values(sessions, of))) or "-"
    return cell


def by_seed(of: Figure, form: str = "{:.1f}") -> Cell:
    """Every session's value in the order of its seed, 'a / b / ...'."""
    def cell(sessions: Sessions) -> str:
        numbers = [of(session) for session in sorted(sessions, key=lambda session: session.seed)]
        return " / ".join("-" if value is None else form.format(value) for value in numbers) or "-"
    return cell


def at_least(of: Figure, threshold: float) -> Cell:
    """'k of n': the sessions whose value is at least `threshold`, of those that have one."""
    def cell(sessions: Sessions) -> str:
        numbers = values(sessions, of)
        return f"{int(np.sum(numbers >= threshold))} of {len(numbers)}"
    return cell


def count(sessions: Sessions) -> str:
    return str(len(sessions))


@dataclass(frozen=True)
class Column:
    header: str
    cell: Cell


Row = tuple[Sequence[str], Sessions]
"""A row's label cells, and the sessions its figures are made of."""


def markdown(labels: Sequence[str], rows: Sequence[Row], columns: Sequence[Column]) -> str:
    """A markdown table: the label columns, then a cell per column made from each row's sessions."""
    if any(not sessions for _, sessions in rows):
        empty = [" ".join(cells) for cells, sessions in rows if not sessions]
        raise LookupError(f"no published session for the row(s) {empty}")

    def line(cells: Iterable[str]) -> str:
        return "| " + " | ".join(cell.replace("|", "\\|") for cell in cells) + " |"  # a | in a cell is not a column
    headers = [*labels, *(column.header for column in columns)]
    lines = [line(headers), line("---" for _ in headers)]
    lines += [line([*cells, *(column.cell(sessions) for column in columns)]) for cells, sessions in rows]
    return "\n".join(lines) + "\n"


def select(sessions: Sessions, part: str, point: str | None = None, variant: str | None = None,
           seeds: Sequence[int] | None = None) -> list[PublishedSession]:
    """The sessions of `part` (and of `point`, `variant`, `seeds` where given)."""
    return [session for session in sessions if session.part == part and point in (None, session.point)
            and variant in (None, session.variant) and (seeds is None or session.seed in seeds)]


def setting(point: str, key: str, default: str = "-") -> str:
    """The value of `key` in a sweep point's label ('preset=paper ae-threshold=0.004' -> 'paper')."""
    pairs = dict(token.split("=", 1) for token in point.split() if "=" in token)
    return pairs.get(key, default)


def grouped(sessions: Iterable[PublishedSession], key: Callable[[PublishedSession], Hashable],
            ) -> dict[Hashable, list[PublishedSession]]:
    """The sessions by `key` of each, in the order each key first comes."""
    found: dict[Hashable, list[PublishedSession]] = {}
    for session in sessions:
        found.setdefault(key(session), []).append(session)
    return found


def groups(sessions: Sessions, parts: Sequence[str]) -> list[tuple[str, str, str, list[PublishedSession]]]:
    """(part, point, variant, sessions) for each group of `parts`, in the order of the parts and of the file."""
    found = grouped((session for part in parts for session in select(sessions, part)),
                    lambda session: (session.part, session.point, session.variant))
    return [(*key, members) for key, members in found.items()]


# The columns the tables share.
SESSIONS = Column("sessions", count)
FINAL_OVER_TEACHER = Column("final cost / teacher's: median / mean", spread(over_teacher("final")))
FINAL_COST = Column("final cost, median", median(figure("final"), "{:.4f}"))
FROZEN = Column("frozen, median (range)", median_range(figure("frozen_fraction"), "{:.0%}"))
FIRST_FROZEN = Column("first frozen [min], median", median(figure("first_frozen_minutes")))
UNFREEZES = Column("unfreezes, median", median(figure("unfreezes"), "{:.0f}"))
REALTIME = Column("real time, median", median(figure("realtime_factor"), "x{:.1f}"))
FROZEN_HALF = Column("frozen at least half", at_least(figure("frozen_fraction"), 0.5))
ARM_COLUMNS = (SESSIONS, FINAL_OVER_TEACHER, FINAL_COST, FROZEN, FIRST_FROZEN, UNFREEZES, REALTIME)
EPSILON_COLUMNS = (SESSIONS, FINAL_OVER_TEACHER, FROZEN, FROZEN_HALF, FIRST_FROZEN, UNFREEZES, REALTIME)


def part_table(parts: Sequence[str], labels: Sequence[str] = ("preset", "variant"),
               columns: Sequence[Column] = ARM_COLUMNS, file: str = ABLATION) -> Callable[[Path], str]:
    """A table of every point and variant of `parts`, labelled by the point's settings named in
    `labels` ('variant' is the variant, 'epsilon' the point's ae-threshold)."""
    def label(point: str, variant: str, name: str) -> str:
        return variant if name == "variant" else setting(point, "ae-threshold" if name == "epsilon" else name)

    def table(data: Path) -> str:
        rows = [([label(point, variant, name) for name in labels], members)
                for _, point, variant, members in groups(read_published(data / file), parts)]
        return markdown(labels, rows, columns)
    return table
