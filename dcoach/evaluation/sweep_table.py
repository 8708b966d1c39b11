"""A sweep's figures per point and variant: the rows, sweep.csv, the Markdown table and a plot
per swept option."""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dcoach.atomic_files import write_atomically
from dcoach.evaluation.grid import GridAxis, Point
from dcoach.evaluation.metrics import effort_figures, final_value, record_entry, session_curve
from dcoach.evaluation.spread import Spread
from dcoach.evaluation.sweep import SweepFolder
from dcoach.evaluation.variant_figures import SessionFigures, VariantRecord, variant_record
from dcoach.scoring import COST, Metric, metric_named


@dataclass(frozen=True)
class Row:
    """The figures of one variant at one point of a sweep."""

    point: Point
    variant: str
    sessions: int
    """Sessions that finished."""
    failed: int
    record: VariantRecord | None
    """The variant's record at the point (None when no session finished)."""
    metric: Metric = COST
    """The task's metric (a return task's columns say final_return)."""

    @property
    def figure_name(self) -> str:
        return self.metric.name

    @property
    def figures(self) -> dict[str, Any] | None:
        """summary.json's entry of the variant at the point (None when no session finished)."""
        return None if self.record is None else record_entry(self.record)

    def final(self) -> Spread | None:
        """The final figures over the sessions, in the metric's own values."""
        return None if self.record is None else self.record.final_shown()


def sweep_rows(folder: SweepFolder, points: list[Point], variants: list[str], sessions: int) -> list[Row]:
    """Per point and variant, the evaluation's figures over the finished sessions."""
    rows = []
    for point in points:
        found: dict[str, list[SessionFigures]] = {variant: [] for variant in variants}
        failed = {variant: 0 for variant in variants}
        for variant in variants:
            for index in range(sessions):
                summary = folder.result(point, variant, index)
                if summary is None:
                    failed[variant] += folder.failure(point, variant, index) is not None
                    continue
                found[variant].append(SessionFigures.of(summary, *session_curve(
                    folder.session_dir(point, variant, index), summary.metric)))
        metric = next((s[0].metric for s in found.values() if s), COST)
        for variant in variants:
            rows.append(Row(point, variant, len(found[variant]), failed[variant],
                            variant_record(variant, found[variant]) if found[variant] else None, metric))
    return rows


def row_values(row: Row) -> dict[str, Any]:
    """A row as CSV cells: the point's options, the variant, and the figures."""
    values: dict[str, Any] = dict(row.point.values)
    final, name, record = row.final(), row.figure_name, row.record
    values.update({"variant": row.variant, "sessions": row.sessions, "failed": row.failed,
                   f"final_{name}_median": final and final.median, f"final_{name}_low": final and final.low,
                   f"final_{name}_high": final and final.high})
    if record is None:
        return values | {column: None for column in row_figures(row.metric)}
    speeds = Spread.of(record.minutes_to_95)
    values["minutes_to_95_median"] = speeds and speeds.median
    for factor in row.metric.effort_factors:
        values[f"teacher_minutes_to_{factor:g}x"] = effort_figures(record.effort[factor])["median"]
    values.update({"success_rate_median": record.success and record.success.median,
                   "frozen_fraction_median": record.summary_median("frozen_fraction", every="frozen_fraction"),
                   "unfreezes_median": record.summary_median("unfreezes", every="frozen_fraction"),
                   f"held_out_{name}_median": record.held_out_final and record.shown_median(record.held_out_final),
                   "realtime_factor_median": record.summary_median("realtime_factor")})
    return values


def row_figures(metric: Metric) -> list[str]:
    """sweep.csv's figure columns after the final's, in order."""
    return (["minutes_to_95_median"] + [f"teacher_minutes_to_{factor:g}x" for factor in metric.effort_factors]
            + ["success_rate_median", "frozen_fraction_median", "unfreezes_median",
               f"held_out_{metric.name}_median", "realtime_factor_median"])


def _cell(value: Any, digits: int = 4) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return "inf" if math.isinf(value) else f"{value:.{digits}f}"
    return str(value)


def write_csv(path: Path, rows: list[Row], commands: list[str]) -> None:
    """sweep.csv: one row per point and variant, with the command that reruns it alone."""
    table = [row_values(row) | {"command": command} for row, command in zip(rows, commands)]
    stream = io.StringIO()
    writer = csv.DictWriter(stream, fieldnames=list(table[0]))
    writer.writeheader()
    for values in table:
        writer.writerow({key: "" if value is None else value for key, value in values.items()})
    write_atomically(path, lambda out: out.write(stream.getvalue()))


def markdown_table(rows: list[Row]) -> str:
    """The sweep's table: point, variant, sessions, median final (central 60%), minutes to 95%,
    success (tasks that have it), time frozen (variants with an encoder), real-time factor."""
    table = [(row, row_values(row)) for row in rows]
    metric = rows[0].metric if rows else COST
    name, digits = metric.name, metric.digits
    has_success = any(values["success_rate_median"] is not None for _, values in table)
    has_freezing = any(values["frozen_fraction_median"] is not None for _, values in table)
    has_held_out = any(values[f"held_out_{name}_median"] is not None for _, values in table)
    header = ["point", "variant", "sessions", f"final {name}", "central 60%", "min to 95%"] + (
        ["success"] if has_success else []) + (["frozen"] if has_freezing else []) + (
        [f"held-out {name}"] if has_held_out else []) + ["realtime"]
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    for row, values in table:
        sessions = f"{row.sessions}" + (f" ({row.failed} failed)" if row.failed else "")
        final = row.final()
        band = "-" if final is None else f"{_cell(final.low, digits)}-{_cell(final.high, digits)}"
        cells = [row.point.label, row.variant, sessions, _cell(values[f"final_{name}_median"], digits), band,
                 _cell(values["minutes_to_95_median"], 1)]
        if has_success:
            cells.append(_cell(values["success_rate_median"], 2))
        if has_freezing:
            cells.append(_cell(values["frozen_fraction_median"], 2))
        if has_held_out:
            cells.append(_cell(values[f"held_out_{name}_median"], digits))
        cells.append(_cell(values["realtime_factor_median"], 1))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _as_number(value: str) -> float | None:
    try:
        return float(value)
    except ValueError:
        return None


def plot_option(path: Path, axis: GridAxis, folder: SweepFolder, points: list[Point], variants: list[str],
                sessions: int, task: str) -> None:
    """The final cost (or return) against one swept option's values, a line per variant (the median of every
    session at that value, whatever the other options) with a band over the central 60%."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    numbers = [_as_number(value) for value in axis.values]
    numeric = all(number is not None for number in numbers)
    xs = np.array(numbers if numeric else range(len(axis.values)), dtype=float)
    figure, plot = plt.subplots(figsize=(7, 4.5))
    metrics: set[str] = set()
    for variant in variants:
        medians, lows, highs = [], [], []
        for value in axis.values:
            finals = [final_value(summary) for point in points if dict(point.values)[axis.option] == value
                      for index in range(sessions)
                      if (summary := folder.result(point, variant, index)) is not None
                      and final_value(summary) is not None]
            metrics.update(summary.metric for point in points for index in range(sessions)
                           if (summary := folder.result(point, variant, index)) is not None)
            medians.append(np.median(finals) if finals else np.nan)
            lows.append(np.percentile(finals, 20) if finals else np.nan)
            highs.append(np.percentile(finals, 80) if finals else np.nan)
        plot.plot(xs, medians, marker="o", label=variant)
        plot.fill_between(xs, lows, highs, alpha=0.2)
    if not numeric:
        plot.set_xticks(xs, axis.values)
    plot.set_xlabel(f"--{axis.option}")
    name = metric_named(metrics.pop()).name if len(metrics) == 1 else COST.name
    plot.set_ylabel(f"final {name} (median; band: central 60%)")
    plot.set_title(f"{task}: final {name} against --{axis.option}", fontsize=10)
    plot.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


__all__ = ["Row", "markdown_table", "plot_option", "row_figures", "row_values", "sweep_rows", "write_csv"]
