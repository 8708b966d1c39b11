"""The evaluation's figures, from sessions' cost curves and summaries: pure functions of arrays.

The paper's measurement: cost against teacher time, the simulated minutes to 95% of the final
improvement over the home cost, and the teacher minutes to reach multiples of the teacher's cost.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import numpy as np

from dcoach.session.summary import SessionSummary


def per_second(costs_csv: Path) -> tuple[np.ndarray, np.ndarray]:
    """A session's costs.csv -> (second s (n,), mean cost over [s - 1, s) (n,)), in teacher time;
    the steps of a demonstration (basic D-COACH) are left out, so its curve starts after it."""
    with open(costs_csv) as stream:
        rows = [row for row in csv.DictReader(stream) if row.get("demonstration", "0") != "1"]
    times = np.array([float(r["time_s"]) for r in rows])
    costs = np.array([float(r["cost"]) for r in rows])
    seconds = np.ceil(times - 1e-9).astype(int)
    edges = np.unique(seconds)
    means = np.array([costs[seconds == s].mean() for s in edges])
    return edges, means


SMOOTHING_SECONDS = 30
"""The plot shows each session's cost as a running mean over this many simulated seconds."""


def trailing_mean(values: np.ndarray, window: int) -> np.ndarray:
    """Mean of the last `window` values at each index (fewer at the start), same length."""
    sums = np.cumsum(np.insert(np.asarray(values, dtype=float), 0, 0.0))
    counts = np.minimum(np.arange(1, len(values) + 1), window)
    return (sums[1:] - sums[np.arange(len(values)) + 1 - counts]) / counts


def minutes_to_95(seconds: np.ndarray, costs: np.ndarray, home: float, final: float) -> float | None:
    """Simulated minutes until the running mean of the cost over SMOOTHING_SECONDS first reaches
    95% of the session's final improvement over the home cost; None if it never improved."""
    if final >= home:
        return None
    smooth = trailing_mean(costs, SMOOTHING_SECONDS)[SMOOTHING_SECONDS - 1:] if len(costs) >= SMOOTHING_SECONDS \
        else trailing_mean(costs, len(costs))[-1:]
    offset = len(costs) - len(smooth)
    level = home - 0.95 * (home - final)
    reached = np.flatnonzero(smooth <= level)
    return float(seconds[reached[0] + offset]) / 60.0 if len(reached) else None


COST_LEVELS = (3.0, 2.0, 1.5)
"""Multiples of the teacher's cost whose teacher time to reach is reported (the human effort)."""


def minutes_to_level(seconds: np.ndarray, costs: np.ndarray, level: float) -> float | None:
    """Teacher minutes until the running mean of the cost over SMOOTHING_SECONDS first is at or
    below `level` (the first full window; a curve shorter than a window counts as one window);
    None if it never is."""
    if len(costs) == 0:
        return None
    window = min(SMOOTHING_SECONDS, len(costs))
    smooth = trailing_mean(costs, window)[window - 1:]
    reached = np.flatnonzero(smooth <= level)
    return float(seconds[reached[0] + window - 1]) / 60.0 if len(reached) else None


def effort_figures(minutes: list[float | None]) -> dict[str, Any]:
    """Median and 20th-80th percentiles of the minutes to a level over sessions, a session that
    never reached it counting as infinitely slow (so a figure is None when too few reached it)."""
    array = np.array([math.inf if m is None else m for m in minutes], dtype=float)

    with np.errstate(invalid="ignore"):
        median, low, high = np.median(array), np.percentile(array, 20), np.percentile(array, 80)

    def figure(value: float) -> float | None:
        return float(value) if math.isfinite(value) else None
    return {"median": figure(median), "low": figure(low), "high": figure(high),
            "sessions_reaching": int(np.sum(np.isfinite(array)))}


def central(values: list[float]) -> dict[str, float]:
    """Median and the interval holding the central 60% (20th to 80th percentiles)."""
    array = np.asarray(values, dtype=float)
    return {"median": float(np.median(array)), "low": float(np.percentile(array, 20)),
            "high": float(np.percentile(array, 80))}


def summarise_variants(summaries: list[SessionSummary], curves: dict[tuple[str, int], tuple[np.ndarray, np.ndarray]],
                       variants: list[str]) -> dict:
    """summary.json's figures from the sessions' summaries and per-second cost curves."""
    result: dict[str, Any] = {"variants": {}}
    for variant in variants:
        rows = [s for s in summaries if s.variant == variant]
        speeds = [minutes_to_95(*curves[(variant, s.seed)], s.home_cost, s.final_cost) for s in rows]
        entry = {
            "sessions": len(rows),
            "final_cost": central([s.final_cost for s in rows]),
            "minutes_to_95_percent": central([m for m in speeds if m is not None]) if any(
                m is not None for m in speeds) else None,
            "sessions_without_improvement": sum(m is None for m in speeds),
            "teacher_minutes_to": {
                f"{factor:g}x_teacher": effort_figures([minutes_to_level(*curves[(variant, s.seed)],
                                                                         factor * s.teacher_cost) for s in rows])
                for factor in COST_LEVELS},
            "demonstration_minutes": central([s.demonstration_minutes for s in rows]),
            "corrections": central([s.corrections for s in rows]),
            "realtime_factor": central([s.realtime_factor for s in rows]),
        }
        if rows and all(s.frozen_fraction is not None for s in rows):
            entry["frozen_fraction"] = central([s.frozen_fraction for s in rows])
            entry["unfreezes"] = central([s.unfreezes for s in rows])
            firsts = [s.first_frozen_minutes for s in rows if s.first_frozen_minutes is not None]
            entry["first_frozen_minutes"] = central(firsts) if firsts else None
            entry["sessions_never_frozen"] = len(rows) - len(firsts)
        if all(s.success is not None for s in rows):
            entry["success_rate"] = central([s.success.success_rate for s in rows])
        result["variants"][variant] = entry
    result["teacher_cost"] = central([s.teacher_cost for s in summaries])
    result["home_cost"] = central([s.home_cost for s in summaries])
    scored = [s.success.teacher_success_rate for s in summaries if s.success is not None]
    if scored:
        result["teacher_success_rate"] = central(scored)
    return result
