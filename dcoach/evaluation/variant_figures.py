"""One variant's figures across its sessions, computed once and read by every table, plot and claim:
per session its levels, curves (taught and held out) and the measures read from them; per variant
their spreads (mean and median with 95% bootstrap intervals, the central 60%).

Every level and curve here is a loss (lower is better; `dcoach.scoring.Metric.loss`): a return is
negated where it is read from a summary or a curve, and `Spread.shown(metric)` turns it back.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from dcoach.evaluation.curve import HELD_OUT, TAUGHT, Curve, final_success_rate, held_out_curve, taught_curve
from dcoach.evaluation.spread import Spread
from dcoach.scoring import Metric, metric_named
from dcoach.session.summary import SessionSummary

UNLEARN_FROM = 10.0
"""The paper's claim 2: B unlearns after about this minute [simulated min]."""
UNLEARN_EARLY = (9.0, 11.0)
"""Minutes over which a session's level is taken as what it had learnt by UNLEARN_FROM."""
UNLEARN_LATE = 2.0
"""The last minutes of a session, compared with UNLEARN_EARLY."""
UNLEARN_RISE = 0.10
"""The absolute rule: a rise of the excess over the floor by more than this fraction is unlearning;
and a dip after UNLEARN_FROM larger than this share of the way from home to the teacher counts."""
GAIN_WINDOW = 1.0
"""Minutes at the start and at the end of a session compared for its gain (claim 4)."""
SPAN_APART = 0.10
"""Home and teacher levels count as apart when the span between them is at least this share of the
teacher's level (the pusher's teacher 0.120-0.125 against a home of 0.121-0.167 is not)."""
CHECKPOINT_MINUTES = (5, 10, 15, 20)
"""Minutes at which the tables give the mean level (over the minute before each)."""
REACH_SHARES = (0.5, 0.8)
"""Claim 3's fixed levels of a return: these shares of the way from the home level to the teacher's."""
REACH_FACTORS = (2.0, 1.5)
"""Claim 3's fixed levels of a cost: these multiples of the teacher's cost."""


def summary_levels(summary: SessionSummary) -> tuple[float | None, float | None, float | None, float | None]:
    """(final, home, teacher, held-out at the end) of a summary in its metric's own values: the one
    place the cost fields and a return task's `returns` differ."""
    if summary.metric == "return":
        returns = summary.returns
        if returns is None:
            return None, None, None, summary.held_out_return
        return returns.final_return, returns.home_return, returns.teacher_return, summary.held_out_return
    return summary.final_cost, summary.home_cost, summary.teacher_cost, summary.held_out_cost


@dataclass(frozen=True)
class ReachLevel:
    """One of claim 3's fixed levels: a multiple of the teacher's cost, or a share of the way from
    the home level to the teacher's (a return has no zero to take multiples from)."""

    label: str
    multiple: float | None = None
    """The level is this multiple of the teacher's figure (a cost)."""
    share: float | None = None
    """The level is this share of the way from home to the teacher."""

    def loss(self, home: float | None, teacher: float | None) -> float | None:
        """The level as a loss for a session of loss levels `home`, `teacher` (None where one it needs
        is unknown)."""
        if teacher is None or (self.multiple is None and home is None):
            return None
        return self.multiple * teacher if self.multiple is not None else home + self.share * (teacher - home)


SHARE_LEVELS = tuple(ReachLevel(f"{share:.0%} of the way from home to the teacher", share=share)
                     for share in REACH_SHARES)
"""Claim 3's levels as REACH_SHARES of the way from home to the teacher: a return's, and a cost's
where its home level is already within the multiples of the teacher's (`within_home`)."""


def reach_levels(metric: Metric) -> tuple[ReachLevel, ...]:
    """Claim 3's levels for `metric`: REACH_FACTORS x the teacher's cost, or SHARE_LEVELS of a return."""
    if metric.higher_is_better:
        return SHARE_LEVELS
    return tuple(ReachLevel(f"{factor:g}x the teacher's {metric.name}", multiple=factor) for factor in REACH_FACTORS)


def measured_levels(metric: Metric) -> tuple[ReachLevel, ...]:
    """Every level a curve's minutes to reach are measured for: `reach_levels`, and for a cost the
    SHARE_LEVELS too (claim 3 reads them where the multiples are within home)."""
    levels = reach_levels(metric)
    return levels if metric.higher_is_better else levels + SHARE_LEVELS


@dataclass(frozen=True, eq=False)
class SessionFigures:
    """One session's levels (losses) and curves."""

    summary: SessionSummary
    metric: Metric
    final: float | None
    """Its final level (the summary's: the last seconds of the taught curve)."""
    home: float | None
    teacher: float | None
    held_out_final: float | None
    """The policy alone at the end (--held-out-episodes), None without."""
    taught: Curve
    held_out: Curve | None
    """The policy alone over time (summary.json's held_out_curve), None without."""
    held_out_success: float | None = None
    """The final policy's success rate on the held-out curve (episodic tasks; None without)."""

    @classmethod
    def of(cls, summary: SessionSummary, seconds: np.ndarray, values: np.ndarray) -> "SessionFigures":
        """A session from its summary and its per-second curve in the metric's values (`session_curve`)."""
        metric = metric_named(summary.metric)
        final, home, teacher, held_out = (metric.loss(value) for value in summary_levels(summary))
        points = summary.held_out_curve
        return cls(summary, metric, final, home, teacher, held_out, taught_curve(seconds, values, metric),
                   held_out_curve(points, metric, summary.session_dir or "summary.json") if points else None,
                   final_success_rate(points) if points else None)

    def curve(self, kind: str) -> Curve | None:
        return self.taught if kind == TAUGHT else self.held_out

    def final_on(self, kind: str) -> float | None:
        """The final level read off the curve `kind`: the summary's final for the taught curve, the
        held-out curve's last point (the final policy) for the held-out one."""
        if kind == TAUGHT:
            return self.final
        return float(self.held_out.losses[-1]) if self.held_out is not None and len(self.held_out.losses) else None

    @property
    def span(self) -> float | None:
        """How far the teacher's level is better than home's (loss units; None if one is unknown)."""
        return None if self.home is None or self.teacher is None else self.home - self.teacher

    @property
    def levels_apart(self) -> bool | None:
        """Whether the span is at least SPAN_APART of the teacher's level (None where unknown)."""
        span = self.span
        return None if span is None else span > 0 and span >= SPAN_APART * abs(self.teacher)


def minutes_to_95_on(curve: Curve, home: float | None, final: float | None) -> float | None:
    """Minutes until `curve` first reaches 95% of the session's own final improvement over home
    (losses); None if it never improved (final no better than home) or a level is unknown."""
    if home is None or final is None or final >= home:
        return None
    return curve.minutes_to(home - 0.95 * (home - final))


def unlearning_ratio(curve: Curve, floor: float | None) -> float | None:
    """Excess over `floor` (a cost's 0, a return's teacher level, in losses) of the mean over the
    last UNLEARN_LATE minutes / of the mean over UNLEARN_EARLY; None if the session is too short or
    its early excess is not positive."""
    if curve.end < UNLEARN_EARLY[1] + UNLEARN_LATE:
        return None
    early, late = curve.level_between(*UNLEARN_EARLY), curve.level_between(curve.end - UNLEARN_LATE, curve.end)
    if early is None or late is None:
        return None
    base = floor or 0.0
    return None if early - base <= 0 else (late - base) / (early - base)


def rise_after(curve: Curve) -> float | None:
    """The late level minus the level at UNLEARN_FROM (loss units: positive is worse): the mean over
    the last UNLEARN_LATE minutes minus the mean over UNLEARN_EARLY; None if too short."""
    if curve.end < UNLEARN_EARLY[1] + UNLEARN_LATE:
        return None
    early, late = curve.level_between(*UNLEARN_EARLY), curve.level_between(curve.end - UNLEARN_LATE, curve.end)
    return None if early is None or late is None else late - early


def gain_share(curve: Curve, home: float | None, teacher: float | None) -> float | None:
    """How far the mean over the last GAIN_WINDOW minutes is better than the better of the first
    GAIN_WINDOW minutes' and `home`, as a share of the way from home to the teacher (losses; None if
    too short, a level is unknown or the span is not positive: `SessionFigures.span` counts those)."""
    if home is None or teacher is None or home - teacher <= 0 or curve.end < 2 * GAIN_WINDOW:
        return None
    early = curve.level_between(0.0, GAIN_WINDOW)
    late = curve.level_between(curve.end - GAIN_WINDOW, curve.end)
    if early is None or late is None:
        return None
    return (min(early, home) - late) / (home - teacher)


@dataclass(frozen=True, eq=False)
class CurveFigures:
    """A variant's measures on one kind of curve, per session (in the order of its sessions) and as
    spreads. Loss units (lower is better), minutes of teacher time."""

    kind: str
    final: tuple[float | None, ...]
    improvement: tuple[float | None, ...]
    """home - final per session (better than home: positive)."""
    rise: tuple[float | None, ...]
    """`rise_after` per session."""
    unlearning: tuple[float | None, ...]
    """`unlearning_ratio` per session."""
    dip: tuple[float | None, ...]
    """The worst dip from the running best after UNLEARN_FROM, per session (loss units)."""
    dip_share: tuple[float | None, ...]
    """The dip as a share of the session's span (None where the span is not positive)."""
    reach: dict[ReachLevel, tuple[float | None, ...]]
    """Claim-3 level (`measured_levels`) -> minutes to reach it per session (None: never)."""
    gain: tuple[float | None, ...]
    values_at: dict[int, Spread | None]
    """The mean level over the minute before each CHECKPOINT_MINUTES."""

    def spread(self, field: str) -> Spread | None:
        """The spread of a per-session field ('final', 'improvement', 'rise', 'dip', ...)."""
        return Spread.of(getattr(self, field))

    def reach_spread(self, level: ReachLevel) -> Spread | None:
        """Minutes to reach `level` over every session, a session that never did counting as infinitely
        slow (None without sessions)."""
        return Spread.of([math.inf if m is None else m for m in self.reach[level]])


def curve_figures(kind: str, sessions: Sequence[SessionFigures]) -> CurveFigures:
    """The measures of `sessions` on their curves of `kind` (each must have one)."""
    curves = [session.curve(kind) for session in sessions]
    metric = sessions[0].metric
    from_teacher = metric.floor == "teacher"
    finals = tuple(session.final_on(kind) for session in sessions)
    dips = tuple(curve.worst_dip_after(UNLEARN_FROM) for curve in curves)
    return CurveFigures(
        kind=kind, final=finals,
        improvement=tuple(None if final is None or s.home is None else s.home - final
                          for s, final in zip(sessions, finals)),
        rise=tuple(rise_after(curve) for curve in curves),
        unlearning=tuple(None if from_teacher and s.teacher is None else
                         unlearning_ratio(curve, s.teacher if from_teacher else None)
                         for s, curve in zip(sessions, curves)),
        dip=dips,
        dip_share=tuple(None if dip is None or not (s.span or 0) > 0 else dip / s.span
                        for s, dip in zip(sessions, dips)),
        reach={level: tuple(None if (loss := level.loss(s.home, s.teacher)) is None else curve.minutes_to(loss)
                            for s, curve in zip(sessions, curves))
               for level in measured_levels(metric)},
        gain=tuple(gain_share(curve, s.home, s.teacher) for s, curve in zip(sessions, curves)),
        values_at={minute: Spread.of([curve.level_between(minute - 1, minute) for curve in curves])
                   for minute in CHECKPOINT_MINUTES})


@dataclass(frozen=True, eq=False)
class VariantRecord:
    """One variant's figures across its sessions."""

    variant: str
    metric: Metric
    sessions: tuple[SessionFigures, ...]
    taught: CurveFigures
    held_out: CurveFigures | None
    """On the held-out curves, where every session has one (None otherwise)."""
    held_out_final: Spread | None
    """The policy alone at the end (--held-out-episodes), where every session has it."""
    minutes_to_95: tuple[float | None, ...]
    """Minutes to 95% of the session's own final improvement (None: it did not improve)."""
    effort: dict[float, tuple[float | None, ...]]
    """metric.effort_factors -> teacher minutes until the taught curve reaches that factor of the
    teacher's figure, per session of a known final (None: never)."""
    success: Spread | None
    """The success rate, where every session has one (episodic tasks)."""
    teacher_success: tuple[float, ...]
    held_out_success: Spread | None = None
    """The final policy's success rate on the held-out curve, where every session has one."""

    @property
    def task(self) -> str:
        return self.sessions[0].summary.task

    @property
    def count(self) -> int:
        return len(self.sessions)

    def on(self, kind: str) -> CurveFigures | None:
        return self.taught if kind == TAUGHT else self.held_out

    def level_spread(self, level: str) -> Spread | None:
        """The spread of a session level, 'home' or 'teacher' (losses)."""
        return Spread.of([getattr(s, level) for s in self.sessions])

    def shown_median(self, spread: Spread | None) -> float | None:
        """The median of a spread of losses in the metric's own values (None for None)."""
        return None if spread is None else self.metric.shown(spread.median)

    def final_shown(self) -> Spread | None:
        """The final figures (the summaries') over the sessions, in the metric's own values."""
        spread = self.taught.spread("final")
        return None if spread is None else spread.shown(self.metric)

    def held_out_median(self) -> float | None:
        """The median of the policy alone at the end, in the metric's values: the summaries' held-out
        figure where every session has one, else the held-out curve's last point; None without."""
        if self.held_out_final is not None:
            return self.shown_median(self.held_out_final)
        return self.shown_median(self.held_out.spread("final")) if self.held_out is not None else None

    def summary_median(self, field: str, every: str | None = None) -> float | None:
        """The median of a SessionSummary field ('realtime_factor') over the sessions that have it;
        with `every`, None unless every session has the field `every` ('frozen_fraction')."""
        if every is not None and any(getattr(s.summary, every) is None for s in self.sessions):
            return None
        spread = Spread.of([getattr(s.summary, field) for s in self.sessions])
        return None if spread is None else spread.median


def variant_record(variant: str, sessions: Sequence[SessionFigures]) -> VariantRecord:
    """The record of a variant's sessions (at least one, all of one task)."""
    if not sessions:
        raise ValueError(f"variant {variant}: a record needs at least one session")
    metric = sessions[0].metric
    sessions = tuple(sessions)
    held_out = all(s.held_out is not None for s in sessions)
    scored = [s for s in sessions if s.final is not None]
    rates = [s.summary.success.success_rate if s.summary.success is not None else None for s in sessions]
    return VariantRecord(
        variant=variant, metric=metric, sessions=sessions, taught=curve_figures(TAUGHT, sessions),
        held_out=curve_figures(HELD_OUT, sessions) if held_out else None,
        held_out_final=(Spread.of([s.held_out_final for s in sessions])
                        if all(s.held_out_final is not None for s in sessions) else None),
        minutes_to_95=tuple(minutes_to_95_on(s.taught, s.home, s.final) for s in scored),
        effort={factor: tuple(None if s.teacher is None else
                              s.taught.minutes_to(metric.loss(metric.effort_level(factor, metric.shown(s.teacher))))
                              for s in scored)
                for factor in metric.effort_factors},
        success=Spread.of(rates) if all(rate is not None for rate in rates) else None,
        teacher_success=tuple(s.summary.success.teacher_success_rate for s in sessions
                              if s.summary.success is not None and s.summary.success.teacher_success_rate is not None),
        held_out_success=(Spread.of([s.held_out_success for s in sessions])
                          if all(s.held_out_success is not None for s in sessions) else None))


__all__ = ["CHECKPOINT_MINUTES", "CurveFigures", "GAIN_WINDOW", "REACH_FACTORS", "REACH_SHARES", "ReachLevel",
           "SHARE_LEVELS", "SPAN_APART", "SessionFigures", "UNLEARN_EARLY", "UNLEARN_FROM", "UNLEARN_LATE",
           "UNLEARN_RISE", "VariantRecord", "curve_figures", "gain_share", "measured_levels", "minutes_to_95_on",
           "reach_levels", "rise_after", "summary_levels", "unlearning_ratio", "variant_record"]
