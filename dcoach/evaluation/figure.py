"""The evaluation's figure (curves.png) and its short table for the terminal."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dcoach.evaluation.curve import SMOOTHING_SECONDS, trailing_mean
from dcoach.scoring import Metric, metric_named
from dcoach.variants import is_variant, variant_spec


LINE_STYLES = (dict(linestyle="-", marker="o", fillstyle="none", markersize=8), dict(linestyle="--", marker="s"),
               dict(linestyle=":", marker="^", fillstyle="none", markersize=8), dict(linestyle="-.", marker="D"),
               dict(linestyle=(0, (5, 1, 1, 1)), marker="v", fillstyle="none", markersize=8),
               dict(linestyle=(0, (1, 2)), marker="P"))
"""One style per variant, colour aside: two variants with equal curves (A never freezing is B)
still show as two lines, one dashed over the other, large open markers around small filled ones."""


def line_style(index: int) -> dict:
    """The matplotlib style of the index-th variant: colour, line style and marker."""
    return dict(color=f"C{index % 10}", **LINE_STYLES[index % len(LINE_STYLES)])


def tidy_log_axis(axis) -> None:
    """Label a log y axis at 1, 2 and 5 of each decade only, as plain numbers: matplotlib labels
    every minor tick of an axis spanning less than a decade, and the labels run into each other."""
    from matplotlib.ticker import LogLocator, NullFormatter, StrMethodFormatter
    low, high = axis.get_ylim()
    decades = np.log10(high / low) if low > 0 and high > low else 1.0
    axis.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0) if decades < 2.5 else (1.0,)))
    axis.yaxis.set_major_formatter(StrMethodFormatter("{x:.3g}"))
    axis.yaxis.set_minor_formatter(NullFormatter())


def draw_median_curve(axis, label: str, curves: list[tuple[np.ndarray, np.ndarray]], index: int = 0) -> None:
    """On `axis`: the median over sessions of their (seconds, values) curves, each a running mean
    over SMOOTHING_SECONDS, against simulated minutes, with the central 60% as a band (over the
    seconds all sessions have; an empty curve, a return before any episode ended, is left out).
    `index`: the variant's place in the figure, which picks its colour, line style and marker."""
    series = [(seconds, values) for seconds, values in curves if len(seconds)]
    if not series:
        return
    # Sessions of a variant share their time axis (a demonstration of the same length).
    common = series[0][0]
    for seconds, _ in series[1:]:
        common = np.intersect1d(common, seconds)
    stack = np.stack([trailing_mean(values[np.isin(seconds, common)], SMOOTHING_SECONDS)
                      for seconds, values in series])
    minutes = common / 60.0
    # About 12 markers a line, each variant's shifted by a point, so that lines drawn one over the
    # other still show every variant's markers.
    every = max(1, len(minutes) // 12)
    style = {"markersize": 5, **line_style(index)}
    line, = axis.plot(minutes, np.median(stack, axis=0), label=f"{label} (median of {len(series)})", linewidth=1.6,
                      markevery=(index % every, every), alpha=0.9, **style)
    axis.fill_between(minutes, np.percentile(stack, 20, axis=0), np.percentile(stack, 80, axis=0), alpha=0.15,
                      color=line.get_color())


def draw_references(axis, metric: Metric, teacher: float | None, home: float | None) -> None:
    """On `axis`: the teacher's level dashed and the home level (`metric.home_label`) dotted."""
    for level, style, label in ((teacher, dict(color="k", linestyle="--"), "teacher"),
                                (home, dict(color="grey", linestyle=":"), metric.home_label)):
        if level is not None:
            axis.axhline(level, label=label, **style)


def value_axis(axis, metric: Metric) -> None:
    """Label `axis`'s y axis with the metric's unit, on a log scale for a metric that takes one."""
    if metric.log_scale:
        axis.set_yscale("log")
        tidy_log_axis(axis)
        axis.set_ylabel(f"{metric.unit}, log scale")
    else:
        axis.set_ylabel(f"{metric.unit}, {'higher' if metric.higher_is_better else 'lower'} is better")


def plot_curves(path: Path, task: str, curves: dict, summary: dict, baselines: tuple[str, ...] = ()) -> None:
    """The cost (or return) curves (left: the median over sessions, as the summary's figures, with
    the central 60% as a band) and the teacher minutes to reach the levels of the teacher's figure
    (right, for the variants not in `baselines`: a horizontal bar a variant and level, or, for a
    level the median session never reached, the words "not reached in N min" on its row).
    summary["metric"] 'return': returns, higher is better."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    metric = metric_named(summary.get("metric", "cost"))
    name = metric.name
    variants = list(summary["variants"])
    taught = [v for v in variants if v not in baselines]
    factors = metric.effort_factors
    rows = len(taught) * len(factors)
    figure, (axis, bars) = plt.subplots(1, 2, figsize=(13, max(5.5, 1.6 + 0.32 * rows)),
                                        gridspec_kw={"width_ratios": [3, 2]})
    for index, variant in enumerate(variants):
        draw_median_curve(axis, variant, [curve for (v, _), curve in sorted(curves.items()) if v == variant], index)
    draw_references(axis, metric, *((summary.get(f"{reference}_{name}") or {}).get("median")
                                    for reference in ("teacher", "home")))
    demonstrating = [v for v in variants if is_variant(v) and variant_spec(v).demonstrates]
    after = f" ({', '.join(demonstrating)}: after its demonstration)" if demonstrating else ""
    axis.set_xlabel(f"teacher time [simulated min]{after}")
    value_axis(axis, metric)
    axis.grid(True, alpha=0.3)
    axis.set_title(f"{task}: {name} while teaching ({SMOOTHING_SECONDS} s running mean; band: central 60%)",
                   fontsize=10)
    # Below the plot, so that it covers no curve and no reference line.
    if axis.get_legend_handles_labels()[0]:
        axis.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=4, fontsize=8, frameon=False)
    draw_effort(bars, summary, taught, variants, metric)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def draw_effort(bars, summary: dict, taught: list[str], variants: list[str], metric: Metric) -> None:
    """On `bars`: the median teacher minutes to reach each level, a row a (level, variant), grouped
    by level; a level not reached is said in words on its row, so that an empty chart still reads."""
    minutes = float(summary.get("minutes") or 1.0)
    sessions = summary["sessions"]
    labels, y = [], 0.0
    name = metric.name
    for factor in metric.effort_factors:
        key = metric.effort_key(factor)
        for variant in taught:
            figure = summary["variants"][variant]["teacher_minutes_to"][key]
            index = variants.index(variant)
            colour = line_style(index)["color"]
            if figure["median"] is None:
                reached = figure["sessions_reaching"]
                bars.barh(y, minutes, height=0.7, color="none", edgecolor=colour, hatch="//", alpha=0.35)
                bars.text(0.02 * minutes, y, f"not reached in {minutes:g} min ({reached} of {sessions} sessions did)",
                          va="center", ha="left", fontsize=8)
            else:
                bars.barh(y, figure["median"], height=0.7, color=colour)
                bars.text(figure["median"] + 0.01 * minutes, y, f"{figure['median']:.1f} min", va="center",
                          ha="left", fontsize=8)
            labels.append(f"{variant}: {factor:g}x teacher {name}")
            y += 1.0
        y += 0.5  # a gap between levels
    positions = [i + 0.5 * (i // max(1, len(taught))) for i in range(len(labels))]
    bars.set_yticks(positions, labels, fontsize=8)
    bars.invert_yaxis()  # the first level on top
    bars.set_xlim(0, minutes * 1.15)
    bars.set_xlabel("teacher minutes to reach the level (median of sessions)")
    bars.set_title(f"human effort: teacher time to reach a {name} level", fontsize=10)
    bars.grid(True, axis="x", alpha=0.3)


def summary_table(summary: dict) -> str:
    """The evaluation's figures as a short table for the terminal (summary.json has them all): the
    final cost, or for summary["metric"] 'return' the final return (higher is better)."""
    metric = metric_named(summary.get("metric", "cost"))
    name, digits = metric.name, metric.digits
    has_success = any("success_rate" in entry for entry in summary["variants"].values())
    has_freezing = any("frozen_fraction" in entry for entry in summary["variants"].values())
    has_held_out = any(f"held_out_{name}" in entry for entry in summary["variants"].values())
    width = len(f"final {name}") + 1
    header = f"{'variant':<10}{'final ' + name:>{width}}  {'central 60%':<17}{'min to 95%':>11}" + (
        f"{'success':>9}" if has_success else "") + (f"{'frozen':>8}" if has_freezing else "") + (
        f"{'held-out':>10}" if has_held_out else "")
    lines = [header]

    def number(value: float | None) -> str:
        return "-" if value is None else f"{value:.{digits}f}"
    for variant, entry in summary["variants"].items():
        final, speed = entry[f"final_{name}"], entry["minutes_to_95_percent"]
        band = f"{'-':<17}" if final is None else f"{number(final['low'])}-{number(final['high']):<10}"
        line = (f"{variant:<10}{number(final and final['median']):>{width}}  {band}"
                f"{'-' if speed is None else format(speed['median'], '.1f'):>11}")
        if has_success:
            rate = entry.get("success_rate")
            line += f"{'-' if rate is None else format(rate['median'], '.2f'):>9}"
        if has_freezing:
            frozen = entry.get("frozen_fraction") if entry.get("sessions_never_frozen", 1) < entry["sessions"] else None
            line += f"{'-' if frozen is None else format(frozen['median'], '.0%'):>8}"
        if has_held_out:
            held_out = entry.get(f"held_out_{name}")
            line += f"{number(held_out and held_out['median']):>10}"
        lines.append(line)
    teacher, home = summary.get(f"teacher_{name}"), summary.get(f"home_{name}")
    lines.append(f"references: teacher {number(teacher and teacher['median'])}, {metric.home_label} "
                 f"{number(home and home['median'])}; {summary['sessions']} "
                 f"session{'' if summary['sessions'] == 1 else 's'} a variant of "
                 f"{summary['minutes']:g} min, {summary['wall_s']:.0f} s wall")
    return "\n".join(lines)


@dataclass(frozen=True)
class CurvePanel:
    """One panel of a comparison figure: each variant's sessions' curves, and the references."""

    title: str
    metric: str
    """'cost' or 'return'."""
    curves: dict[str, list[tuple[np.ndarray, np.ndarray]]]
    """variant -> its sessions' (seconds, values) curves."""
    teacher: float | None = None
    home: float | None = None


def plot_panels(path: Path, panels: list[CurvePanel], columns: int = 2) -> None:
    """A figure of `panels` side by side (`columns` a row): in each, every variant's median curve
    with its central 60%, the teacher's level dashed and the home level dotted."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    columns = max(1, min(columns, len(panels)))
    rows = max(1, -(-len(panels) // columns))
    # constrained: leaves the suptitle its own room above the panels' titles
    figure, axes = plt.subplots(rows, columns, figsize=(6.5 * columns, 4.2 * rows), squeeze=False, layout="constrained")
    variants = sorted({variant for panel in panels for variant in panel.curves})
    for axis, panel in zip(axes.flat, panels):
        for variant, curves in panel.curves.items():
            draw_median_curve(axis, variant, curves, variants.index(variant))  # one style a variant in every panel
        draw_references(axis, metric_named(panel.metric), panel.teacher, panel.home)
        value_axis(axis, metric_named(panel.metric))
        axis.set_xlabel("teacher time [simulated min]")
        axis.set_title(panel.title, fontsize=9)
        axis.grid(True, alpha=0.3)
        if axis.get_legend_handles_labels()[0]:  # a panel with no finished session has nothing to name
            axis.legend(fontsize=7, loc="best")
    for axis in list(axes.flat)[len(panels):]:
        axis.set_visible(False)
    figure.suptitle(f"median over sessions of a {SMOOTHING_SECONDS} s running mean; band: central 60%", fontsize=9)
    figure.savefig(path, dpi=100)
    plt.close(figure)
