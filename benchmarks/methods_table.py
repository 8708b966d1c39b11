"""The methods study's table (docs/methods.md), from its published parts (docs/data/methods-*).

A row is one part's variant: a task, the seed set and the teacher (the ideal simulated teacher, or
one of the CLIC repository's teacher models). Its figures are the policy's alone, read off each
session's held-out curve (5 episodes every 2 minutes of teacher time): the held-out figure against
the session's teacher at fixed minutes, and the minutes until the held-out curve first reaches
claim 3's levels (2x and 1.5x the teacher's cost, or 50% and 80% of the way from home to the
teacher's return). A session that never reaches a level counts as infinitely slow, so that a
median of "never" says most did not.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from benchmarks.claims_table import session_figures
from benchmarks.methods_study import CHOSEN_DEFAULT, IDEAL_DEFAULT_PART
from benchmarks.published import PublishedSession, read_study
from benchmarks.published_tables import SESSIONS, Column, Figure, Sessions, grouped, groups, markdown, spread
from dcoach.evaluation.spread import bootstrap_interval
from dcoach.evaluation.variant_figures import ReachLevel, reach_levels
from dcoach.scoring import Metric, metric_named

METHODS_DATA = ("methods-2026-12-24", "methods-2026-12-25")
"""The published parts of the methods study (benchmarks/methods_study.py): a folder a publication."""
CHECKPOINTS = (4.0, 8.0, 20.0)
"""Minutes of teacher time at which the held-out figure is given (the targets' 4 and 8, the end)."""
IDEAL = "ideal"
"""The teacher column of a part without a teacher model."""


def methods_sessions(data: Path) -> list[PublishedSession]:
    """Every published session of the methods study: those of each folder of METHODS_DATA in `data`."""
    return [session for folder in METHODS_DATA for session in read_study(data / folder)]


def held_out_over_teacher(minute: float) -> Figure:
    """The policy alone at `minute` over the session's teacher's figure on the same episodes."""
    def ratio(session: PublishedSession) -> float | None:
        value, teacher = session.held_out.get(minute), session.figures.get("teacher")
        return None if value is None or not teacher else value / teacher
    return ratio


def minutes_to(level: ReachLevel) -> Figure:
    """Teacher minutes until the session's held-out curve first reaches `level` (inf: never; None
    where its home or teacher level is unknown)."""
    def minutes(session: PublishedSession) -> float | None:
        figures = session_figures(session)
        loss = level.loss(figures.home, figures.teacher)
        if loss is None or figures.held_out is None:
            return None
        reached = figures.held_out.minutes_to(loss)
        return math.inf if reached is None else reached
    return minutes


def minutes_cell(of: Figure) -> Callable[[Sessions], str]:
    """'median [95% interval] (k of n)': minutes over the sessions, k of them reaching the level."""
    def cell(sessions: Sessions) -> str:
        numbers = np.array([value for value in map(of, sessions) if value is not None], dtype=float)
        if not len(numbers):
            return "-"

        def shown(value: float) -> str:
            return "never" if math.isinf(value) else f"{value:g}"
        low, high = bootstrap_interval(numbers, np.median)  # the evaluation's: a bound of inf is "never"
        return (f"{shown(float(np.median(numbers)))} [{shown(low)}-{shown(high)}] "
                f"({int(np.sum(np.isfinite(numbers)))} of {len(numbers)})")
    return cell


def teacher_of(point: str) -> str:
    """A part's teacher from its sweep point ('preset=tuned teacher-absolute=true' ->
    'teacher-absolute=true'; IDEAL without a teacher setting)."""
    settings = [token for token in point.split() if token.startswith("teacher")]
    return " ".join(settings) or IDEAL


def variant_of(point: str, variant: str) -> str:
    """A row's method: its variant with the part's learner settings beside it ('preset=tuned
    random-shift=4', 'C' -> 'C, random-shift=4'; the preset and the teacher's settings are not the
    learner's)."""
    settings = [token for token in point.split() if not token.startswith(("teacher", "preset="))]
    return ", ".join([variant, *settings])


STUDY_MINUTES = 20.0
"""The methods study's session length; a part of shorter sessions says so in its method's name."""


def method_of(session: PublishedSession) -> str:
    """A session's method as rows and lines name it: `variant_of` its point and variant, with its
    minutes where they are not STUDY_MINUTES ('A, replay-interval=1 (10 min)'), so that a shorter
    part of the same settings and seeds is not pooled with a whole one."""
    method = variant_of(session.point, session.variant)
    minutes = session.figures.get("minutes")
    return method if minutes in (None, STUDY_MINUTES) else f"{method} ({minutes:g} min)"


def by_part(sessions: Sessions) -> dict[str, list[PublishedSession]]:
    """The sessions by their part, in the order the parts first come."""
    return grouped(sessions, lambda session: session.part)


def seeds_of(sessions: Sessions) -> str:
    seeds = sorted(session.seed for session in sessions)
    return f"{seeds[0]}-{seeds[-1]}" if len(seeds) > 1 else str(seeds[0])


def held_out_columns(metric: Metric) -> list[Column]:
    """The policy alone's columns: against the teacher at CHECKPOINTS, then the minutes to claim 3's
    levels (`metric` sets the levels and says cost or return)."""
    shown = "held-out return / expert's" if metric.higher_is_better else "held-out cost / teacher's"
    return [*(Column(f"{shown} at {minute:g} min: median / mean", spread(held_out_over_teacher(minute)))
              for minute in CHECKPOINTS),
            *(Column(f"minutes to {level.label}: median (reached)", minutes_cell(minutes_to(level)))
              for level in reach_levels(metric))]


def methods_table(task: str) -> Callable[[Path], str]:
    """The methods study's table of `task`: each published part's variants, the policy alone against
    the teacher at CHECKPOINTS and the minutes to claim 3's levels (a task's metric sets its levels)."""
    def table(data: Path) -> str:
        sessions = [session for session in methods_sessions(data) if session.figures["task"] == task]
        links = ", ".join(f"[docs/data/{folder}](data/{folder}/)" for folder in METHODS_DATA)
        if not sessions:
            return f"No part of the methods study on {task} is published yet (data: {links}).\n"
        columns = [SESSIONS, *held_out_columns(metric_named(sessions[0].metric))]
        parts = list(dict.fromkeys(session.part for session in sessions))
        rows = [((seeds_of(members), teacher_of(point), method_of(members[0])), members)
                for _, point, variant, members in groups(sessions, parts)]
        rows.sort(key=lambda row: (row[0][1] != IDEAL, row[0][1]))  # the ideal teacher's parts first
        return markdown(("seeds", "teacher", "variant"), rows, columns) + f"\nData: {links}.\n"
    return table


DEFAULT_TARGETS = ((4.0, 2.0), (8.0, 1.5))
"""The tuned default's targets on the reacher (issue: the default chosen for learning): the policy
alone at most 2x the teacher's cost by minute 4 and 1.5x by minute 8, as the median of 7 on each
seed set."""
CANDIDATES = ("A", "B", "C")
"""The variants the tuned default is chosen among (the D-COACH variants, with their encoder
options); BD-COACH, CLIC and HG-DAgger are measured against them in the methods table."""


def targets_cell(sessions: Sessions) -> str:
    """Per seed set, whether the median held-out ratio meets each of DEFAULT_TARGETS ('met' / 'not
    met'), the medians given: '0-6: 3.26 > 2, 1.92 > 1.5 (not met)'."""
    parts = []
    for members in by_part(sessions).values():  # a part is one seed set
        medians = [np.median([value for value in map(held_out_over_teacher(minute), members) if value is not None]
                             or [math.nan]) for minute, _ in DEFAULT_TARGETS]
        met = all(value <= bound for value, (_, bound) in zip(medians, DEFAULT_TARGETS))
        shown = ", ".join(f"{value:.2f} {'<=' if value <= bound else '>'} {bound:g}"
                          for value, (_, bound) in zip(medians, DEFAULT_TARGETS))
        parts.append(f"{seeds_of(members)}: {shown} ({'met' if met else 'not met'})")
    return "; ".join(parts)


def default_candidates_table(data: Path) -> str:
    """The tuned default's candidates on the reacher with the ideal teacher: each D-COACH variant and
    encoder option of the methods study pooled over the seed sets it ran on (the held-out figure at
    the targets' minutes, the minutes to 2x and 1.5x), and the targets' check per seed set."""
    sessions = [session for session in methods_sessions(data) if session.figures["task"] == "reacher"
                and teacher_of(session.point) == IDEAL and session.variant in CANDIDATES]
    if not sessions:
        return "No part of the methods study on the reacher is published yet.\n"
    rows = grouped(sessions, method_of)
    columns = [SESSIONS, *held_out_columns(metric_named("cost")),
               Column("the targets (2x by minute 4, 1.5x by minute 8): medians per seed set", targets_cell)]
    labelled = [((method, ", ".join(seeds_of(part) for part in by_part(members).values())), members)
                for method, members in rows.items()]
    return markdown(("variant", "seeds"), labelled, columns)


TEACHER_TARGET = 1.3
"""The target under a teacher that errs (issue: beyond the paper): the best method's held-out cost at
most this many times what the ideal teacher gives the tuned default on the same seeds."""
FINAL_MINUTE = CHECKPOINTS[-1]
DEFAULT_METHOD = variant_of(" ".join(CHOSEN_DEFAULT), "A")
"""The reacher's tuned default as a row's method: 'A, random-shift=4, replay-interval=1'."""


def final_cost(session: PublishedSession) -> float | None:
    """The policy alone's held-out cost at the session's end (FINAL_MINUTE)."""
    return session.held_out.get(FINAL_MINUTE)


def final_costs(sessions: Sessions) -> np.ndarray:
    return np.array([value for value in map(final_cost, sessions) if value is not None], dtype=float)


def median_cell(numbers: np.ndarray, form: str = "{:.4f}") -> str:
    """'median [95% interval] (n)' ('-' for none)."""
    if not len(numbers):
        return "-"
    low, high = bootstrap_interval(numbers, np.median)
    return f"{form.format(np.median(numbers))} [{form.format(low)}-{form.format(high)}] ({len(numbers)})"


def best_method(sessions: Sessions) -> tuple[str, list[PublishedSession]]:
    """The method (variant and learner settings) with the lowest median held-out cost at FINAL_MINUTE."""
    methods = grouped(sessions, method_of)
    return min(methods.items(), key=lambda item: float(np.median(final_costs(item[1]))))


def paired_ratios(sessions: Sessions, reference: Sessions) -> np.ndarray:
    """Each session's final held-out cost over the reference session's of the same seed."""
    by_seed = {session.seed: final_cost(session) for session in reference}
    return np.array([final_cost(session) / by_seed[session.seed] for session in sessions
                     if by_seed.get(session.seed) and final_cost(session) is not None], dtype=float)


def target_verdict(ratios: np.ndarray) -> str:
    """Whether the median ratio is within TEACHER_TARGET, and whether its interval says so too."""
    if not len(ratios):
        return "-"
    low, high = bootstrap_interval(ratios, np.median)
    verdict = "yes" if np.median(ratios) <= TEACHER_TARGET else "no"
    separated = high <= TEACHER_TARGET or low > TEACHER_TARGET
    return verdict if separated else f"{verdict} (the interval holds {TEACHER_TARGET:g})"


def teacher_target_cells(members: Sessions, ideal: Sessions) -> tuple[str, ...]:
    """One teacher model's row of `teacher_targets_table` from its sessions and the ideal teacher's
    default's: the best method found once, its ratios paired once."""
    name, best = best_method(members)
    seeds = {member.seed for member in members}
    ratios = paired_ratios(best, ideal)
    return (f"{len(members)} ({seeds_of(members)})", name, median_cell(final_costs(best)),
            median_cell(final_costs([session for session in members if method_of(session) == DEFAULT_METHOD])),
            median_cell(final_costs([session for session in ideal if session.seed in seeds])),
            median_cell(ratios, "{:.2f}"), target_verdict(ratios))


def teacher_targets_table(data: Path) -> str:
    """Under each teacher model on the reacher: the method with the lowest median held-out cost at
    FINAL_MINUTE, the tuned default under the same teacher, and the best against the tuned default
    taught by the ideal teacher (IDEAL_DEFAULT_PART), paired by seed (the target: within TEACHER_TARGET)."""
    sessions = [session for session in methods_sessions(data) if session.figures["task"] == "reacher"
                and final_cost(session) is not None]
    noisy = grouped([s for s in sessions if teacher_of(s.point) != IDEAL], lambda s: teacher_of(s.point))
    if not noisy:
        return "No part of the methods study with a teacher model is published yet.\n"
    ideal = [session for session in sessions if session.part == IDEAL_DEFAULT_PART]
    at = f"held-out cost at {FINAL_MINUTE:g} min: median [interval] (n)"
    headers = ("teacher", "sessions", "best method", f"its {at}", f"the tuned default under this teacher: {at}",
               f"the tuned default, ideal teacher, same seeds: {at}",
               "best / ideal default, paired by seed: median [interval] (n)", f"within {TEACHER_TARGET:g}x")
    rows = [((teacher, *teacher_target_cells(members, ideal)), members) for teacher, members in noisy.items()]
    return markdown(headers, rows, [])
