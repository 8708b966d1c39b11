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

from dcoach.evaluation.curve import SMOOTHING_SECONDS, TAUGHT, Curve, trailing_mean
from dcoach.evaluation.spread import Spread
from dcoach.evaluation.variant_figures import (SessionFigures, VariantRecord, minutes_to_95_on, summary_levels,
                                              variant_record)
from dcoach.scoring import COST, metric_named
from dcoach.session.summary import SessionSummary

COST_LEVELS = COST.effort_factors
"""Multiples of the teacher's cost whose teacher time to reach is reported (the human effort)."""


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
    """A session's curve per second of teacher time, in the metric's own values: its cost
    (`per_second` of costs.csv) or, for a metric read per episode, its return (`per_second_returns`
    of rewards.csv)."""
    measure = metric_named(metric)
    path = Path(session_dir) / measure.steps_file
    return per_second_returns(path) if measure.per_episode else per_second(path)


def final_value(summary: SessionSummary) -> float | None:
    """A session's final figure in its metric's values: its final cost, or its final return."""
    return summary_levels(summary)[0]


def minutes_to_95(seconds: np.ndarray, losses: np.ndarray, home: float | None, final: float | None) -> float | None:
    """Simulated minutes until the running mean of the loss (a cost; a return negated) over
    SMOOTHING_SECONDS first reaches 95% of the session's final improvement over the home level
    (losses too); None if it never improved, or if either level is unknown."""
    return minutes_to_95_on(Curve(TAUGHT, np.asarray(seconds, dtype=float) / 60.0, np.asarray(losses, dtype=float)),
                            home, final)


def minutes_to_level(seconds: np.ndarray, losses: np.ndarray, level: float) -> float | None:
    """Teacher minutes until the running mean of the loss over SMOOTHING_SECONDS first is at or
    below `level` (the first full window; a curve shorter than a window counts as one window);
    None if it never is."""
    return Curve(TAUGHT, np.asarray(seconds, dtype=float) / 60.0, np.asarray(losses, dtype=float)).minutes_to(level)


def effort_figures(minutes: list[float | None] | tuple[float | None, ...]) -> dict[str, Any]:
    """Median and 20th-80th percentiles of the minutes to a level over sessions, a session that
    never reached it counting as infinitely slow (so a figure is None when too few reached it;
    all are None without sessions, as for a variant none of whose episodes ended)."""
    spread = Spread.of([math.inf if m is None else m for m in minutes] or [math.inf])
    return {**spread.central(), "sessions_reaching": sum(m is not None for m in minutes)}


def central(values: list[float | None] | tuple[float | None, ...]) -> dict[str, float | None] | None:
    """Median and the interval holding the central 60% (20th to 80th percentiles) of the known
    values; None if none is known."""
    spread = Spread.of(values)
    return None if spread is None else spread.central()


def record_entry(record: VariantRecord) -> dict[str, Any]:
    """summary.json's entry of a variant: its record's figures in the metric's own values, median and
    central 60% each."""
    metric, name = record.metric, record.metric.name
    scored = [s for s in record.sessions if s.final is not None]
    speeds = record.minutes_to_95

    def shown(spread: Spread | None) -> dict[str, float | None] | None:
        return None if spread is None else spread.shown(metric).central()
    entry: dict[str, Any] = {
        "sessions": record.count,
        f"final_{name}": shown(Spread.of([s.final for s in scored])),
        "minutes_to_95_percent": central(speeds),
        "sessions_without_improvement": sum(m is None for m in speeds),
        "teacher_minutes_to": {metric.effort_key(factor): effort_figures(minutes)
                               for factor, minutes in record.effort.items()},
        "demonstration_minutes": central([s.summary.demonstration_minutes for s in record.sessions]),
        "corrections": central([s.summary.corrections for s in record.sessions]),
        "realtime_factor": central([s.summary.realtime_factor for s in record.sessions]),
    }
    if metric.per_episode:
        entry["sessions_without_an_episode"] = record.count - len(scored)
    if all(s.summary.frozen_fraction is not None for s in record.sessions):
        firsts = [s.summary.first_frozen_minutes for s in record.sessions if s.summary.first_frozen_minutes is not None]
        entry.update(frozen_fraction=central([s.summary.frozen_fraction for s in record.sessions]),
                     unfreezes=central([s.summary.unfreezes for s in record.sessions]),
                     first_frozen_minutes=central(firsts),
                     sessions_never_frozen=record.count - len(firsts))
    if record.success is not None:
        entry["success_rate"] = record.success.central()
    if record.held_out_final is not None:  # --held-out-episodes: the policy alone
        entry[f"held_out_{name}"] = shown(record.held_out_final)
    return entry


def session_figures(summaries: list[SessionSummary],
                    curves: dict[tuple[str, int], tuple[np.ndarray, np.ndarray]]) -> list[SessionFigures]:
    """Each summary with its per-second curve (`curves[(variant, seed)]`, in the metric's values)."""
    return [SessionFigures.of(s, *curves[(s.variant, s.seed)]) for s in summaries]


def summarise_variants(summaries: list[SessionSummary], curves: dict[tuple[str, int], tuple[np.ndarray, np.ndarray]],
                       variants: list[str], metric: str = "cost") -> dict:
    """summary.json's figures from the sessions' summaries and per-second curves (of the metric's
    values: costs, or returns, whose keys then say return and whose teacher levels are fractions of
    the teacher's return; a session none of whose episodes has ended is left out of the final figures)."""
    measure, name = metric_named(metric), metric_named(metric).name
    sessions = session_figures(summaries, curves)
    records = [variant_record(variant, [s for s in sessions if s.summary.variant == variant]) for variant in variants]
    result: dict[str, Any] = {"variants": {record.variant: record_entry(record) for record in records}}
    for level in ("teacher", "home"):
        spread = Spread.of([getattr(s, level) for s in sessions])
        result[f"{level}_{name}"] = None if spread is None else spread.shown(measure).central()
    rates = [rate for record in records for rate in record.teacher_success]
    if rates:
        result["teacher_success_rate"] = central(rates)
    return result
