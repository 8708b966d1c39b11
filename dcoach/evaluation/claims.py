"""The paper's claims about its ablation and its DDPG baseline, measured on variants' records
(`variant_figures.VariantRecord`) so that each could fail either way. Every verdict says which
curve it read and which statistic it used.

The curve: the held-out curve (the policy scored alone at fixed minutes, without the teacher) where
every session of the compared variants has one; the taught curve (costs.csv / rewards.csv, which
the teacher's corrections flatter) otherwise. The statistics: means (the paper plots the mean of
its runs) and medians, each with a 95% bootstrap interval (`spread`), so a reader sees whether the
sessions separate two variants.

(1) A and B well ahead of C: C's improvement over the home level below half of A's (the paper made
this comparison on Car Racing; on the arm it did not). By means and by medians; the interval is of
mean(C) - mean(A)/2, which lies below 0 where the sessions show it.
(2) B unlearns after about minute 10, A does not. The comparison: per session, the late level
(last UNLEARN_LATE minutes) minus the level at minute 10 (UNLEARN_EARLY); B's against A's, with the
interval of the difference of their means (reproduced when it lies above 0 and B's own rise does;
not separated when it holds 0). Beside it the absolute rule per variant (the median session's late
excess over the floor more than UNLEARN_RISE above its early one), and dips: per session the worst
rise above the running best after minute 10, counted where it exceeds UNLEARN_RISE of the way from
home to the teacher (a dip that recovers escapes both other measures).
(3) How fast each variant learns: minutes to fixed levels (2x and 1.5x the teacher's cost; for a
return, or a cost whose home level is already within those, 50% and 80% of the way from home to the
teacher), a session that never reaches one shown as never; the minutes to 95% of its own final
gain beside, labelled (a variant that barely learns reaches its own small gain soonest).
(4) DDPG, learning from the reward alone, shows no improvement in 20 minutes: its gain (the last
GAIN_WINDOW minutes over the better of the first GAIN_WINDOW minutes and the home level, as a
share of the way from home to the teacher) below NO_GAIN. A session whose home and teacher levels
are not apart (span not positive, or under SPAN_APART of the teacher's level) has no ratio: it is
counted and reported, and a task where most are so says so instead of a ratio.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dcoach.evaluation.curve import HELD_OUT, TAUGHT
from dcoach.evaluation.spread import Spread, describe, difference_interval
from dcoach.evaluation.variant_figures import (CHECKPOINT_MINUTES, GAIN_WINDOW, SHARE_LEVELS, SPAN_APART,
                                              UNLEARN_EARLY, UNLEARN_FROM, UNLEARN_LATE, UNLEARN_RISE, ReachLevel,
                                              VariantRecord, reach_levels)
from dcoach.scoring import Metric

NO_GAIN = 0.10
"""A gain below this share of the way from the home level to the teacher's counts as none."""
PAPER_ABLATION_TASKS = ("car_racing",)
"""Where the paper compared A, B and C (its Car Racing); it made no such comparison on the arm or on Duckie Racing."""

REPRODUCED, NOT_REPRODUCED, NOT_SEPARATED, UNKNOWN, MEASURED = (
    "reproduced", "not reproduced", "not separated", "-", "measured")
"""A verdict's outcomes: NOT_SEPARATED where the interval of a difference holds 0, UNKNOWN where the
variants' sessions cannot tell (too short, levels unknown), MEASURED for claim 3 (no threshold)."""


@dataclass(frozen=True)
class Verdict:
    """One claim, measured."""

    claim: int
    """1-4, as the module's docstring numbers them."""
    title: str
    """What is claimed, in words."""
    outcome: str
    """REPRODUCED, NOT_REPRODUCED, NOT_SEPARATED, UNKNOWN or MEASURED."""
    curve: str
    """The curve it read: TAUGHT or HELD_OUT."""
    statistic: str
    """The statistic it used, in words."""
    details: tuple[str, ...] = ()
    """The figures behind it, a line each."""

    @property
    def holds(self) -> bool | None:
        """True reproduced, False not reproduced, None otherwise."""
        return {REPRODUCED: True, NOT_REPRODUCED: False}.get(self.outcome)


def compared_curve(*records: VariantRecord) -> str:
    """HELD_OUT where every session of `records` has a held-out curve, TAUGHT otherwise."""
    return HELD_OUT if all(record.held_out is not None for record in records) else TAUGHT


def curve_words(kind: str) -> str:
    return ("held-out curve (the policy alone)" if kind == HELD_OUT else
            "taught curve (recorded while the teacher corrects)")


def known(values: tuple[float | None, ...]) -> list[float]:
    return [value for value in values if value is not None]


def amount(value: float | None, metric: Metric, unit: str = "") -> str:
    """A difference of losses in words: the metric's digits (a return's loss is its negation)."""
    return "-" if value is None else f"{value:.{metric.digits}f}{unit}"


def share_of(c: Spread | None, a: Spread | None, statistic: str) -> float | None:
    """C's statistic / A's (None where either is unknown or A did not improve)."""
    if c is None or a is None or getattr(a, statistic) <= 0:
        return None
    return getattr(c, statistic) / getattr(a, statistic)


def claim_one(a: VariantRecord, c: VariantRecord) -> Verdict:
    """C below half of A's improvement, by means (the verdict) and by medians (beside)."""
    kind = compared_curve(a, c)
    a_gains, c_gains = known(a.on(kind).improvement), known(c.on(kind).improvement)
    a_spread, c_spread = Spread.of(a_gains), Spread.of(c_gains)
    by_mean, by_median = share_of(c_spread, a_spread, "mean"), share_of(c_spread, a_spread, "median")
    where = ("the paper's own comparison (Car Racing)" if a.task in PAPER_ABLATION_TASKS else
             f"the paper compared A, B and C on Car Racing only: {a.task} extends it")
    details = [f"{where}",
               f"improvement over home, A: {describe(a_spread, a.metric.digits)}",
               f"improvement over home, C: {describe(c_spread, c.metric.digits)}",
               f"C's share of A's: by means {format_number(by_mean, '.2f')}, by medians {format_number(by_median, '.2f')}"]
    if by_mean is None:
        outcome = UNKNOWN
    else:
        low, high = difference_interval(c_gains, [0.5 * g for g in a_gains])
        details.append(f"mean C - mean A / 2: 95% interval [{amount(low, a.metric)}, {amount(high, a.metric)}]"
                       + (f" (holds 0: {a.count} and {c.count} sessions do not separate them)" if low <= 0 <= high else ""))
        # C's mean gain below half of A's is C - A/2 below 0: the interval decides, as for claim 2
        outcome = REPRODUCED if high < 0 else NOT_REPRODUCED if low > 0 else NOT_SEPARATED
        if by_median is not None and (by_median < 0.5) != (by_mean < 0.5):
            details.append(f"means and medians disagree: by medians it is {'' if by_median < 0.5 else 'not '}reproduced")
    return Verdict(1, "C below half of A's improvement", outcome, kind,
                   "mean improvement over the home level (median beside), final level of the curve", tuple(details))


def claim_two(a: VariantRecord, b: VariantRecord) -> list[Verdict]:
    """B against A (the comparison), the absolute rule, and the dips after minute 10."""
    kind = compared_curve(a, b)
    metric = a.metric
    a_rise, b_rise = known(a.on(kind).rise), known(b.on(kind).rise)
    title = f"B unlearns after minute {UNLEARN_FROM:g} and A does not"
    verdicts = []
    if not a_rise or not b_rise:
        verdicts.append(Verdict(2, title, UNKNOWN, kind, "mean rise from minute 10 to the end, B - A",
                                (f"sessions too short: needs {UNLEARN_EARLY[1] + UNLEARN_LATE:g} min",)))
    else:
        low, high = difference_interval(b_rise, a_rise)
        b_low = Spread.of(b_rise).mean_interval[0]
        outcome = (REPRODUCED if low > 0 and b_low > 0 else NOT_SEPARATED if low <= 0 <= high else NOT_REPRODUCED)
        worse = "a fall of the return" if metric.higher_is_better else "a rise of the cost"
        details = (f"per session, the level over the last {UNLEARN_LATE:g} min minus the level over minutes "
                   f"{UNLEARN_EARLY[0]:g}-{UNLEARN_EARLY[1]:g} ({worse} is positive)",
                   f"A: {describe(Spread.of(a_rise), metric.digits)}",
                   f"B: {describe(Spread.of(b_rise), metric.digits)}",
                   f"mean B - mean A: {amount(np.mean(b_rise) - np.mean(a_rise), metric)}, 95% interval "
                   f"[{amount(low, metric)}, {amount(high, metric)}]; median B - median A: "
                   f"{amount(float(np.median(b_rise) - np.median(a_rise)), metric)}, 95% interval "
                   + "[{}, {}]".format(*(amount(v, metric) for v in difference_interval(b_rise, a_rise, np.median))))
        verdicts.append(Verdict(2, title + " (B against A)", outcome, kind,
                                "difference of the mean rise after minute 10, with its 95% bootstrap interval",
                                details))
    a_ratio, b_ratio = Spread.of(a.on(kind).unlearning), Spread.of(b.on(kind).unlearning)
    if a_ratio is None or b_ratio is None:
        verdicts.append(Verdict(2, title + " (absolute rule)", UNKNOWN, kind, "median unlearning ratio"))
    else:
        b_unlearns, a_unlearns = b_ratio.median > 1 + UNLEARN_RISE, a_ratio.median > 1 + UNLEARN_RISE
        verdicts.append(Verdict(
            2, title + " (absolute rule)", REPRODUCED if b_unlearns and not a_unlearns else NOT_REPRODUCED, kind,
            f"median unlearning ratio above {1 + UNLEARN_RISE:g}",
            (f"unlearning ratio, A: {describe(a_ratio, 2)}; unlearns: {a_unlearns}",
             f"unlearning ratio, B: {describe(b_ratio, 2)}; unlearns: {b_unlearns}")))
    verdicts.append(dips(a, b, kind))
    return verdicts


def dips(a: VariantRecord, b: VariantRecord, kind: str) -> Verdict:
    """Sessions whose curve dips after minute 10 by more than UNLEARN_RISE of the way from home to the
    teacher: reproduced where B has more such sessions than A and A has none."""
    lines, counts = [], {}
    for record in (a, b):
        figures = record.on(kind)
        shares = known(figures.dip_share)
        counts[record.variant] = sum(share > UNLEARN_RISE for share in shares)
        lines.append(f"{record.variant}: {counts[record.variant]} of {len(shares)} sessions dip; worst dip "
                     f"{describe(Spread.of(known(figures.dip)), record.metric.digits)}")
    if not known(a.on(kind).dip_share) or not known(b.on(kind).dip_share):
        outcome = UNKNOWN
    else:
        outcome = REPRODUCED if counts[b.variant] > counts[a.variant] == 0 else NOT_REPRODUCED
    return Verdict(2, f"B dips after minute {UNLEARN_FROM:g} and A does not (dips)", outcome, kind,
                   f"sessions whose worst drop from the running best after minute {UNLEARN_FROM:g} exceeds "
                   f"{UNLEARN_RISE:.0%} of the way from home to the teacher", tuple(lines))


def reach_words(spread: Spread | None, minutes: tuple[float | None, ...]) -> str:
    """'median 4.5 min [3.0, 6.0], 6 of 7 reached' or 'never (0 of 7 reached)'."""
    reached = sum(m is not None for m in minutes)
    if spread is None or not math.isfinite(spread.median):
        return f"never (the median session did not reach it; {reached} of {len(minutes)} reached)"
    low, high = spread.median_interval
    bound = ("never" if math.isinf(value) else f"{value:.1f}" for value in (low, high))
    return f"median {spread.median:.1f} min [{next(bound)}, {next(bound)}], {reached} of {len(minutes)} reached"


def within_home(records: dict[str, VariantRecord], level: ReachLevel) -> bool:
    """Whether `level` is no better than the home level in most sessions of `records`: standing
    still reaches it, so minutes to it measure nothing (the pusher's home is within 1.2x its teacher's cost)."""
    losses = [(s.home, level.loss(s.home, s.teacher)) for record in records.values() for s in record.sessions]
    known_losses = [(home, loss) for home, loss in losses if home is not None and loss is not None]
    return 2 * sum(loss >= home for home, loss in known_losses) > len(known_losses)


def home_within_words(records: dict[str, VariantRecord], levels: tuple[ReachLevel, ...]) -> str:
    """Why claim 3 reads shares of the way instead of `levels`: the median home and teacher levels."""
    first = next(iter(records.values()))
    home, teacher = (Spread.of([getattr(s, name) for record in records.values() for s in record.sessions
                                if getattr(s, name) is not None]) for name in ("home", "teacher"))
    where = ("" if home is None or teacher is None else
             f" (median home {amount(abs(home.median), first.metric)} against a teacher of "
             f"{amount(abs(teacher.median), first.metric)})")
    return (f"the home level on {first.task} is already within {' and '.join(level.label for level in levels)}{where}: "
            f"standing still reaches them, so the levels are shares of the way from home to the teacher instead")


def claim_three(records: dict[str, VariantRecord]) -> Verdict:
    """Minutes to fixed levels per variant, and (labelled) minutes to 95% of its own final gain. A
    cost's levels are multiples of the teacher's, unless the home level already reaches one of
    them (`within_home`): then shares of the way from home to the teacher, as for a return."""
    kind = compared_curve(*records.values())
    metric = next(iter(records.values())).metric
    lines = []
    levels = reach_levels(metric)
    if any(level.multiple is not None and within_home(records, level) for level in levels):
        lines.append(home_within_words(records, levels))
        levels = SHARE_LEVELS
    for level in levels:
        for variant, record in records.items():
            figures = record.on(kind)
            lines.append(f"{level.label}, {variant}: {reach_words(figures.reach_spread(level), figures.reach[level])}")
    for variant, record in records.items():
        lines.append(f"{variant}, minutes to 95% of its own final gain (taught curve; not comparable across "
                     f"variants: a small gain is reached soon): {describe(Spread.of(known(record.minutes_to_95)), 1)}")
    return Verdict(3, "how fast each variant learns", MEASURED, kind,
                   "median minutes to a fixed level (never counting as slowest), with its 95% bootstrap interval",
                   tuple(lines))


def claim_four(ddpg: VariantRecord, minutes: float) -> Verdict:
    """DDPG without improvement, on the sessions whose home and teacher levels are apart."""
    kind = compared_curve(ddpg)
    figures = ddpg.on(kind)
    spans = [s.span for s in ddpg.sessions]
    not_positive = sum(span is not None and span <= 0 for span in spans)
    apart = [s.levels_apart for s in ddpg.sessions]
    narrow = sum(flag is False for flag in apart) - not_positive
    gains = [gain for gain, flag in zip(figures.gain, apart) if flag and gain is not None]
    title = f"DDPG without improvement in {minutes:g} min"
    statistic = (f"median gain of the last {GAIN_WINDOW:g} min over the better of the first {GAIN_WINDOW:g} min and "
                 f"home, as a share of the way from home to the teacher; below {NO_GAIN:g} counts as none")
    span_line = (f"{not_positive} of {len(spans)} sessions with a span (home - teacher) not positive, {narrow} under "
                 f"{SPAN_APART:.0%} of the teacher's level: no ratio for them")
    if sum(flag is True for flag in apart) * 2 < len(apart):
        median_span = Spread.of([span for span in spans if span is not None])
        teacher = Spread.of([s.teacher for s in ddpg.sessions])
        where = ("" if median_span is None or teacher is None else
                 f" (median span {amount(median_span.median, ddpg.metric)} against a teacher of "
                 f"{amount(abs(teacher.median), ddpg.metric)})")
        return Verdict(4, title, UNKNOWN, kind, statistic,
                       (f"the home and teacher levels are not apart on {ddpg.task}{where}: no ratio", span_line))
    spread = Spread.of(gains)
    if spread is None:
        return Verdict(4, title, UNKNOWN, kind, statistic, ("sessions too short to tell", span_line))
    outcome = REPRODUCED if spread.median < NO_GAIN else NOT_REPRODUCED
    return Verdict(4, title, outcome, kind, statistic, (f"gain: {describe(spread, 2)}", span_line))


def claims(records: dict[str, VariantRecord], minutes: float = 20.0) -> list[Verdict]:
    """The claims the variants 'A', 'B', 'C' and 'ddpg' among `records` can speak to, in order: 1
    where A and C ran, 2 where A and B did, 3 where two of A, B, C did, 4 where DDPG did."""
    a, b, c, ddpg = (records.get(name) for name in ("A", "B", "C", "ddpg"))
    verdicts = []
    if a is not None and c is not None:
        verdicts.append(claim_one(a, c))
    if a is not None and b is not None:
        verdicts += claim_two(a, b)
    ablation = {name: record for name in ("A", "B", "C") if (record := records.get(name)) is not None}
    if len(ablation) >= 2:
        verdicts.append(claim_three(ablation))
    if ddpg is not None:
        verdicts.append(claim_four(ddpg, minutes))
    return verdicts


def format_number(value: float | None, spec: str) -> str:
    return "-" if value is None else format(value, spec)


__all__ = ["CHECKPOINT_MINUTES", "GAIN_WINDOW", "HELD_OUT", "MEASURED", "NOT_REPRODUCED", "NOT_SEPARATED", "NO_GAIN",
           "PAPER_ABLATION_TASKS", "REPRODUCED", "TAUGHT", "UNKNOWN", "UNLEARN_EARLY", "UNLEARN_LATE", "UNLEARN_RISE", "Verdict",
           "claim_four", "claim_one", "claim_three", "claim_two", "claims", "compared_curve"]
