"""The evaluation's figures, from sessions' curves and summaries: pure functions of arrays.

The paper's measurement: cost (or, for a task scored by its return, the episode return) against
teacher time, the simulated minutes to 95% of the final improvement over the home action's level,
and the teacher minutes to reach multiples of the teacher's cost (fractions of its return).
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


def per_second_returns(rewards_csv: Path) -> tuple[np.ndarray, np.ndarray]:
    """A session's rewards.csv -> (second s (n,), the return of the last episode that ended by s
    (n,)), from the second the first episode ended to the session's last, in teacher time.
    Episodes with demonstration steps (basic D-COACH's opening, the teacher driving) are left
    out; no episode ended: two empty arrays."""
    with open(rewards_csv) as stream:
        rows = list(csv.DictReader(stream))
    totals: dict[str, float] = {}
    demonstrated: set[str] = set()
    ends: list[tuple[float, str]] = []
    for row in rows:
        totals[row["episode"]] = totals.get(row["episode"], 0.0) + float(row["reward"])
        if row["demonstration"] == "1":
            demonstrated.add(row["episode"])
        if row["episode_end"] == "1":
            ends.append((float(row["time_s"]), row["episode"]))
    ends = [(time_s, episode) for time_s, episode in ends if episode not in demonstrated]
    if not ends:
        return np.zeros(0, dtype=int), np.zeros(0)
    end_seconds = np.ceil(np.array([time_s for time_s, _ in ends]) - 1e-9).astype(int)
    returns = np.array([totals[episode] for _, episode in ends])
    seconds = np.arange(end_seconds[0], int(np.ceil(float(rows[-1]["time_s"]) - 1e-9)) + 1)
    latest = np.searchsorted(end_seconds, seconds, side="right") - 1
    return seconds, returns[latest]


def session_curve(session_dir: Path, metric: str = "cost") -> tuple[np.ndarray, np.ndarray]:
    """A session's curve per second of teacher time: its cost (`per_second` of costs.csv) or,
    for a task scored by its return, its return (`per_second_returns` of rewards.csv)."""
    from dcoach.session.outputs import steps_file
    path = Path(session_dir) / steps_file(metric)
    return per_second_returns(path) if metric == "return" else per_second(path)


def final_value(summary: SessionSummary) -> float | None:
    """A session's final figure: its final cost, or its final return."""
    return summary.returns.final_return if summary.metric == "return" and summary.returns else summary.final_cost


SMOOTHING_SECONDS = 30
"""The plot shows each session's cost as a running mean over this many simulated seconds."""


def trailing_mean(values: np.ndarray, window: int) -> np.ndarray:
    """Mean of the last `window` values at each index (fewer at the start), same length."""
    sums = np.cumsum(np.insert(np.asarray(values, dtype=float), 0, 0.0))
    counts = np.minimum(np.arange(1, len(values) + 1), window)
    return (sums[1:] - sums[np.arange(len(values)) + 1 - counts]) / counts


def minutes_to_95(seconds: np.ndarray, costs: np.ndarray, home: float | None, final: float | None,
                  higher_is_better: bool = False) -> float | None:
    """Simulated minutes until the running mean of the cost over SMOOTHING_SECONDS first reaches
    95% of the session's final improvement over the home cost; None if it never improved, or if
    either level is unknown. higher_is_better: `costs` are returns, improving upwards from the home
    action's `home`."""
    if home is None or final is None:
        return None
    if higher_is_better:
        # The same measure on the negated returns: an improvement is then a fall, as for a cost.
        return minutes_to_95(seconds, -np.asarray(costs, dtype=float), -home, -final) if len(costs) else None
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
RETURN_LEVELS = (0.5, 0.8, 0.95)
"""Fractions of the teacher's return whose teacher time to reach is reported, for a return."""


def levels(metric: str) -> tuple[float, ...]:
    """The factors of the teacher's figure whose teacher time to reach is reported."""
    return RETURN_LEVELS if metric == "return" else COST_LEVELS


def minutes_to_level(seconds: np.ndarray, costs: np.ndarray, level: float,
                     higher_is_better: bool = False) -> float | None:
    """Teacher minutes until the running mean of the cost over SMOOTHING_SECONDS first is at or
    below `level` (the first full window; a curve shorter than a window counts as one window);
    None if it never is. higher_is_better: `costs` are returns, to be at or above `level`."""
    if higher_is_better:
        return minutes_to_level(seconds, -np.asarray(costs, dtype=float), -level)
    if len(costs) == 0:
        return None
    window = min(SMOOTHING_SECONDS, len(costs))
    smooth = trailing_mean(costs, window)[window - 1:]
    reached = np.flatnonzero(smooth <= level)
    return float(seconds[reached[0] + window - 1]) / 60.0 if len(reached) else None


def effort_figures(minutes: list[float | None]) -> dict[str, Any]:
    """Median and 20th-80th percentiles of the minutes to a level over sessions, a session that
    never reached it counting as infinitely slow (so a figure is None when too few reached it;
    all are None without sessions, as for a variant none of whose episodes ended)."""
    array = np.array([math.inf if m is None else m for m in minutes] or [math.inf], dtype=float)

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
                       variants: list[str], metric: str = "cost") -> dict:
    """summary.json's figures from the sessions' summaries and per-second curves (of costs, or
    of returns for metric 'return': the keys then say return, and the teacher levels are
    fractions of the teacher's return; a session none of whose episodes has ended is left out
    of the return figures)."""
    higher = metric == "return"
    name = "return" if higher else "cost"

    def references(summary: SessionSummary) -> tuple[float | None, float | None]:
        if higher:
            returns = summary.returns
            return (returns.teacher_return, returns.home_return) if returns is not None else (None, None)
        return summary.teacher_cost, summary.home_cost

    result: dict[str, Any] = {"variants": {}}
    for variant in variants:
        rows = [s for s in summaries if s.variant == variant]
        scored = [s for s in rows if final_value(s) is not None]
        speeds = [minutes_to_95(*curves[(variant, s.seed)], references(s)[1], final_value(s), higher)
                  for s in scored]
        entry = {
            "sessions": len(rows),
            f"final_{name}": central([final_value(s) for s in scored]) if scored else None,
            "minutes_to_95_percent": central([m for m in speeds if m is not None]) if any(
                m is not None for m in speeds) else None,
            "sessions_without_improvement": sum(m is None for m in speeds),
            "teacher_minutes_to": {
                f"{factor:g}x_teacher": effort_figures([minutes_to_level(*curves[(variant, s.seed)],
                                                                         factor * references(s)[0], higher)
                                                        for s in scored])
                for factor in levels(metric)},
            "demonstration_minutes": central([s.demonstration_minutes for s in rows]),
            "corrections": central([s.corrections for s in rows]),
            "realtime_factor": central([s.realtime_factor for s in rows]),
        }
        if higher:
            entry["sessions_without_an_episode"] = len(rows) - len(scored)
        if rows and all(s.frozen_fraction is not None for s in rows):
            entry["frozen_fraction"] = central([s.frozen_fraction for s in rows])
            entry["unfreezes"] = central([s.unfreezes for s in rows])
            firsts = [s.first_frozen_minutes for s in rows if s.first_frozen_minutes is not None]
            entry["first_frozen_minutes"] = central(firsts) if firsts else None
            entry["sessions_never_frozen"] = len(rows) - len(firsts)
        if all(s.success is not None for s in rows):
            entry["success_rate"] = central([s.success.success_rate for s in rows])
        held_out = [s.held_out_return if higher else s.held_out_cost for s in rows]
        if rows and all(value is not None for value in held_out):  # --held-out-episodes: the policy alone
            entry[f"held_out_{name}"] = central(held_out)
        result["variants"][variant] = entry
    teacher = [references(s)[0] for s in summaries if references(s)[0] is not None]
    home = [references(s)[1] for s in summaries if references(s)[1] is not None]
    result[f"teacher_{name}"] = central(teacher) if teacher or not higher else None
    result[f"home_{name}"] = central(home) if home or not higher else None
    scored = [s.success.teacher_success_rate for s in summaries if s.success is not None]
    if scored:
        result["teacher_success_rate"] = central(scored)
    return result
