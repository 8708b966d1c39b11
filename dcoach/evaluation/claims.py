"""The paper's claims about its ablation and its DDPG baseline, measured on a set of finished sessions.

(1) A and B are well ahead of C: in the paper's Car Racing C gains less than half of A's improvement
over the starting policy by 20 minutes. Here: C's median improvement over the home level (the home
pose's cost - final cost; for a task scored by its return, final return - the home action's) is
below half of A's; where the sessions scored their policies alone at the end (held-out episodes)
it is judged on that figure too, which the teacher's corrections during the session cannot flatter.
(2) B "unlearns" after about ten minutes and A does not. Here a session unlearns when its mean cost
over the last UNLEARN_LATE minutes is more than UNLEARN_RISE above its mean cost over the minutes
UNLEARN_EARLY (for a return: when its shortfall from the teacher's return grows so); a variant
unlearns when the median session does.
(3) How fast each variant learns: minutes to 95% of its final improvement (the evaluation's figure).
(4) DDPG, learning from the reward alone, shows no improvement in 20 minutes. Here a session's gain
is how far its mean figure over the last GAIN_WINDOW minutes is better than the better of its first
GAIN_WINDOW minutes and the home level (holding still; a DDPG that flails at first and then holds
still has gained nothing), as a share of the way from the home level to the teacher's; a variant
shows no improvement when its median session's gain is below NO_GAIN. (The evaluation's
`sessions_without_improvement` is another, coarser figure: final no better than home.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dcoach.session.summary import SessionSummary

UNLEARN_EARLY = (9.0, 11.0)
"""Minutes over which a session's cost is taken as what it had learnt by ten minutes."""
UNLEARN_LATE = 2.0
"""The last minutes of a session, compared with UNLEARN_EARLY."""
UNLEARN_RISE = 0.10
"""A rise of the cost by more than this fraction counts as unlearning."""
GAIN_WINDOW = 1.0
"""Minutes at the start and at the end of a session compared for its gain (claim 4)."""
NO_GAIN = 0.10
"""A gain below this share of the way from the home level to the teacher's counts as none."""
CHECKPOINT_MINUTES = (5, 10, 15, 20)
"""Minutes at which the table gives the mean cost (over the minute before each)."""


def mean_cost_between(seconds: np.ndarray, costs: np.ndarray, start_min: float, end_min: float) -> float | None:
    """Mean of a per-second curve over (start_min, end_min] [min]; None if no second lies there."""
    inside = (seconds > 60 * start_min) & (seconds <= 60 * end_min)
    return float(np.mean(costs[inside])) if inside.any() else None


def unlearning_ratio(seconds: np.ndarray, costs: np.ndarray, teacher_return: float | None = None) -> float | None:
    """Mean cost over the last UNLEARN_LATE minutes / over UNLEARN_EARLY (None if too short). With
    `teacher_return`, `costs` are returns and the ratio is of their shortfalls from it."""
    end = seconds[-1] / 60.0 if len(seconds) else 0.0
    if end < UNLEARN_EARLY[1] + UNLEARN_LATE:
        return None
    early = mean_cost_between(seconds, costs, *UNLEARN_EARLY)
    late = mean_cost_between(seconds, costs, end - UNLEARN_LATE, end)
    if early is None or late is None:
        return None
    if teacher_return is not None:
        early, late = teacher_return - early, teacher_return - late
    return None if early <= 0 else late / early


def gain_share(seconds: np.ndarray, values: np.ndarray, home: float | None, teacher: float | None,
               higher_is_better: bool) -> float | None:
    """How far a session's mean figure over its last GAIN_WINDOW minutes is better than the better
    of its first GAIN_WINDOW minutes' and `home`, as a share of the way from `home` to `teacher`
    (None if the session is too short, either level is unknown or the teacher is no better than home)."""
    if home is None or teacher is None:
        return None
    end = seconds[-1] / 60.0 if len(seconds) else 0.0
    span = teacher - home if higher_is_better else home - teacher
    if end < 2 * GAIN_WINDOW or span <= 0:
        return None
    early = mean_cost_between(seconds, values, 0.0, GAIN_WINDOW)
    late = mean_cost_between(seconds, values, end - GAIN_WINDOW, end)
    if early is None or late is None:
        return None
    if higher_is_better:
        return (late - max(early, home)) / span
    return (min(early, home) - late) / span


@dataclass(frozen=True)
class Levels:
    """A session's final, home and teacher figures in its task's metric, and its held-out one (the
    policy alone after the session; None without held-out episodes). A figure is None where it
    could not be measured: on a real arm the teacher's and home costs, for a task scored by its
    return any of them in a session too short for an episode to end."""

    final: float | None
    home: float | None
    teacher: float | None
    held_out: float | None = None

    @classmethod
    def of(cls, summary: SessionSummary) -> "Levels":
        if summary.metric == "return":
            returns = summary.returns
            return cls(returns.final_return, returns.home_return, returns.teacher_return, summary.held_out_return)
        return cls(summary.final_cost, summary.home_cost, summary.teacher_cost, summary.held_out_cost)

    def improvement(self, value: float | None, higher_is_better: bool) -> float | None:
        """How far `value` is better than the home level (None where either is unknown)."""
        if value is None or self.home is None:
            return None
        return value - self.home if higher_is_better else self.home - value


@dataclass(frozen=True)
class VariantFigures:
    """One variant's figures over its sessions (medians), in its task's metric: a cost (lower is
    better) or a return (higher is better). Each median is over the sessions that have the figure
    (None if none has it); the held-out figures need every session to have one."""

    sessions: int
    final: float | None
    improvement: float | None
    """Median improvement over the home level (home - final for a cost, final - home for a return)."""
    teacher: float | None
    minutes_to_95: float | None
    held_out: float | None
    """Median held-out figure, where every session has one."""
    held_out_improvement: float | None
    """Its median improvement over the home level."""
    values_at: dict[int, float | None]
    """Mean cost (or return) over the minute before each of CHECKPOINT_MINUTES, median over sessions."""
    unlearning: float | None
    """Median unlearning_ratio."""
    gain: float | None
    """Median gain_share (claim 4)."""
    frozen_fraction: float | None
    first_frozen_minutes: float | None
    unfreezes: float | None
    realtime_factor: float
    metric: str = "cost"


def median_or_none(values: list[float | None]) -> float | None:
    kept = [v for v in values if v is not None]
    return float(np.median(kept)) if kept else None


def variant_figures(summaries: list[SessionSummary], curves: list[tuple[np.ndarray, np.ndarray]],
                    minutes_to_95: list[float | None]) -> VariantFigures:
    """The figures of one variant's sessions: their summaries, per-second curves (costs, or
    returns for a task scored by its return) and minutes to 95%, in the same order."""
    metric = summaries[0].metric
    levels = [Levels.of(s) for s in summaries]
    values_at = {minute: median_or_none([mean_cost_between(s, c, minute - 1, minute) for s, c in curves])
                 for minute in CHECKPOINT_MINUTES}
    higher = metric == "return"
    held_out = all(level.held_out is not None for level in levels)
    return VariantFigures(
        sessions=len(summaries),
        final=median_or_none([level.final for level in levels]),
        improvement=median_or_none([level.improvement(level.final, higher) for level in levels]),
        teacher=median_or_none([level.teacher for level in levels]),
        minutes_to_95=median_or_none(minutes_to_95),
        held_out=median_or_none([level.held_out for level in levels]) if held_out else None,
        held_out_improvement=(median_or_none([level.improvement(level.held_out, higher) for level in levels])
                              if held_out else None),
        values_at=values_at,
        unlearning=median_or_none([None if higher and level.teacher is None else
                                   unlearning_ratio(s, c, level.teacher if higher else None)
                                   for (s, c), level in zip(curves, levels)]),
        gain=median_or_none([gain_share(s, c, level.home, level.teacher, higher)
                             for (s, c), level in zip(curves, levels)]),
        frozen_fraction=median_or_none([s.frozen_fraction for s in summaries]),
        first_frozen_minutes=median_or_none([s.first_frozen_minutes for s in summaries]),
        unfreezes=median_or_none([s.unfreezes for s in summaries]),
        realtime_factor=float(np.median([s.realtime_factor for s in summaries])),
        metric=metric)


@dataclass(frozen=True)
class Claims:
    """The claims for one set of variants: whether each holds, and the numbers."""

    c_below_half_of_a: bool | None
    """Claim 1 (None without A and C)."""
    c_share_of_a: float | None
    """C's improvement / A's."""
    c_below_half_of_a_held_out: bool | None
    """Claim 1 on the held-out figures (None unless every session of A and C has one)."""
    c_share_of_a_held_out: float | None
    b_unlearns: bool | None
    a_unlearns: bool | None
    """Claim 2 holds when B unlearns and A does not."""
    ddpg_without_improvement: bool | None = None
    """Claim 4 (None without DDPG, or where its sessions are too short to tell)."""
    ddpg_gain: float | None = None
    """DDPG's median gain_share."""

    @property
    def unlearning_reproduced(self) -> bool | None:
        if self.b_unlearns is None or self.a_unlearns is None:
            return None
        return self.b_unlearns and not self.a_unlearns


def claims(figures: dict[str, VariantFigures]) -> Claims:
    """The claims from the figures of variants 'A', 'B', 'C' and 'ddpg' (any may be missing)."""
    a, b, c, ddpg = figures.get("A"), figures.get("B"), figures.get("C"), figures.get("ddpg")

    def c_share(improvement: str) -> float | None:
        """C's improvement / A's, by the field `improvement` of both (None where either lacks it
        or A did not improve)."""
        if a is None or c is None or getattr(a, improvement) is None or getattr(c, improvement) is None:
            return None
        return getattr(c, improvement) / getattr(a, improvement) if getattr(a, improvement) > 0 else None
    share, held_out = c_share("improvement"), c_share("held_out_improvement")

    def unlearns(entry: VariantFigures | None) -> bool | None:
        if entry is None or entry.unlearning is None:
            return None
        return entry.unlearning > 1.0 + UNLEARN_RISE
    return Claims(c_below_half_of_a=None if share is None else share < 0.5, c_share_of_a=share,
                  c_below_half_of_a_held_out=None if held_out is None else held_out < 0.5,
                  c_share_of_a_held_out=held_out, b_unlearns=unlearns(b), a_unlearns=unlearns(a),
                  ddpg_without_improvement=None if ddpg is None or ddpg.gain is None else ddpg.gain < NO_GAIN,
                  ddpg_gain=None if ddpg is None else ddpg.gain)


__all__ = ["CHECKPOINT_MINUTES", "Claims", "GAIN_WINDOW", "Levels", "NO_GAIN", "UNLEARN_EARLY", "UNLEARN_LATE",
           "UNLEARN_RISE", "VariantFigures",
           "claims", "gain_share", "mean_cost_between", "unlearning_ratio", "variant_figures"]
