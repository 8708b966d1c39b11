"""The paper's three claims about its ablation, measured on a set of finished sessions.

(1) A and B are well ahead of C: in the paper's Car Racing C gains less than half of A's improvement
over the starting policy by 20 minutes. Here: C's median improvement over the home pose's cost
(home - final) is below half of A's.
(2) B "unlearns" after about ten minutes and A does not. Here a session unlearns when its mean cost
over the last UNLEARN_LATE minutes is more than UNLEARN_RISE above its mean cost over the minutes
UNLEARN_EARLY; a variant unlearns when the median session does.
(3) How fast each variant learns: minutes to 95% of its final improvement (the evaluation's figure).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

UNLEARN_EARLY = (9.0, 11.0)
"""Minutes over which a session's cost is taken as what it had learnt by ten minutes."""
UNLEARN_LATE = 2.0
"""The last minutes of a session, compared with UNLEARN_EARLY."""
UNLEARN_RISE = 0.10
"""A rise of the cost by more than this fraction counts as unlearning."""
CHECKPOINT_MINUTES = (5, 10, 15, 20)
"""Minutes at which the table gives the mean cost (over the minute before each)."""


def mean_cost_between(seconds: np.ndarray, costs: np.ndarray, start_min: float, end_min: float) -> float | None:
    """Mean of a per-second cost curve over (start_min, end_min] [min]; None if no second lies there."""
    inside = (seconds > 60 * start_min) & (seconds <= 60 * end_min)
    return float(np.mean(costs[inside])) if inside.any() else None


def unlearning_ratio(seconds: np.ndarray, costs: np.ndarray) -> float | None:
    """Mean cost over the last UNLEARN_LATE minutes / over UNLEARN_EARLY (None if too short)."""
    end = seconds[-1] / 60.0 if len(seconds) else 0.0
    if end < UNLEARN_EARLY[1] + UNLEARN_LATE:
        return None
    early = mean_cost_between(seconds, costs, *UNLEARN_EARLY)
    late = mean_cost_between(seconds, costs, end - UNLEARN_LATE, end)
    return None if not early or late is None else late / early


@dataclass(frozen=True)
class VariantFigures:
    """One variant's figures over its sessions (medians)."""

    sessions: int
    final_cost: float
    improvement: float
    """Median of home cost - final cost."""
    teacher_cost: float
    minutes_to_95: float | None
    costs_at: dict[int, float | None]
    """Mean cost over the minute before each of CHECKPOINT_MINUTES, averaged over sessions."""
    unlearning: float | None
    """Median unlearning_ratio."""
    frozen_fraction: float | None
    first_frozen_minutes: float | None
    unfreezes: float | None
    realtime_factor: float


def median_or_none(values: list[float | None]) -> float | None:
    kept = [v for v in values if v is not None]
    return float(np.median(kept)) if kept else None


def variant_figures(summaries: list, curves: list[tuple[np.ndarray, np.ndarray]],
                    minutes_to_95: list[float | None]) -> VariantFigures:
    """The figures of one variant's sessions: summaries (SessionSummary), their per-second cost
    curves and minutes to 95%, in the same order."""
    costs_at = {}
    for minute in CHECKPOINT_MINUTES:
        costs_at[minute] = median_or_none([mean_cost_between(s, c, minute - 1, minute) for s, c in curves])
    return VariantFigures(
        sessions=len(summaries),
        final_cost=float(np.median([s.final_cost for s in summaries])),
        improvement=float(np.median([s.home_cost - s.final_cost for s in summaries])),
        teacher_cost=float(np.median([s.teacher_cost for s in summaries])),
        minutes_to_95=median_or_none(minutes_to_95),
        costs_at=costs_at,
        unlearning=median_or_none([unlearning_ratio(s, c) for s, c in curves]),
        frozen_fraction=median_or_none([s.frozen_fraction for s in summaries]),
        first_frozen_minutes=median_or_none([s.first_frozen_minutes for s in summaries]),
        unfreezes=median_or_none([s.unfreezes for s in summaries]),
        realtime_factor=float(np.median([s.realtime_factor for s in summaries])))


@dataclass(frozen=True)
class Claims:
    """The three claims for one set of variants: whether each holds, and the numbers."""

    c_below_half_of_a: bool | None
    """Claim 1 (None without A and C)."""
    c_share_of_a: float | None
    """C's improvement / A's."""
    b_unlearns: bool | None
    a_unlearns: bool | None
    """Claim 2 holds when B unlearns and A does not."""

    @property
    def unlearning_reproduced(self) -> bool | None:
        if self.b_unlearns is None or self.a_unlearns is None:
            return None
        return self.b_unlearns and not self.a_unlearns


def claims(figures: dict[str, VariantFigures]) -> Claims:
    """The claims from the figures of variants 'A', 'B', 'C' (any may be missing)."""
    a, b, c = figures.get("A"), figures.get("B"), figures.get("C")
    share = c.improvement / a.improvement if a is not None and c is not None and a.improvement > 0 else None

    def unlearns(entry: VariantFigures | None) -> bool | None:
        if entry is None or entry.unlearning is None:
            return None
        return entry.unlearning > 1.0 + UNLEARN_RISE
    return Claims(c_below_half_of_a=None if share is None else share < 0.5, c_share_of_a=share,
                  b_unlearns=unlearns(b), a_unlearns=unlearns(a))


__all__ = ["CHECKPOINT_MINUTES", "Claims", "UNLEARN_EARLY", "UNLEARN_LATE", "UNLEARN_RISE", "VariantFigures",
           "claims", "mean_cost_between", "unlearning_ratio", "variant_figures"]
