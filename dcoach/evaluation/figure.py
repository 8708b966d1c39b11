"""The evaluation's figure (curves.png) and its short table for the terminal."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dcoach.evaluation.metrics import SMOOTHING_SECONDS, levels, trailing_mean


def draw_median_curve(axis, label: str, curves: list[tuple[np.ndarray, np.ndarray]]) -> None:
    """On `axis`: the median over sessions of their (seconds, values) curves, each a running mean
    over SMOOTHING_SECONDS, against simulated minutes, with the central 60% as a band (over the
    seconds all sessions have; an empty curve, a return before any episode ended, is left out)."""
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
    axis.plot(minutes, np.median(stack, axis=0), label=f"{label} (median of {len(series)})")
    axis.fill_between(minutes, np.percentile(stack, 20, axis=0), np.percentile(stack, 80, axis=0), alpha=0.2)


def draw_references(axis, metric: str, teacher: float | None, home: float | None) -> None:
    """On `axis`: the teacher's level dashed and the home pose's (or home action's, for a return) dotted."""
    home_label = "home action" if metric == "return" else "home pose"
    for level, style, label in ((teacher, dict(color="k", linestyle="--"), "teacher"),
                                (home, dict(color="grey", linestyle=":"), home_label)):
        if level is not None:
            axis.axhline(level, label=label, **style)


def plot_curves(path: Path, task: str, curves: dict, summary: dict, baselines: tuple[str, ...] = ()) -> None:
    """The cost (or return) curves (left: the median over sessions, as the summary's figures, with
    the central 60% as a band) and the teacher minutes to reach the levels of the teacher's figure
    (right, for the variants not in `baselines`; a level that the median session never reached gets
    no bar but a mark saying so). summary["metric"] 'return': returns, higher is better."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    metric = summary.get("metric", "cost")
    name = "return" if metric == "return" else "cost"
    figure, (axis, bars) = plt.subplots(1, 2, figsize=(13, 5.5), gridspec_kw={"width_ratios": [3, 2]})
    for variant in summary["variants"]:
        draw_median_curve(axis, variant, [curve for (v, _), curve in sorted(curves.items()) if v == variant])
    draw_references(axis, metric, *((summary.get(f"{reference}_{name}") or {}).get("median")
                                    for reference in ("teacher", "home")))
    after = " (basic: after its demonstration)" if "basic" in summary["variants"] else ""
    axis.set_xlabel(f"teacher time [simulated min]{after}")
    if name == "return":
        axis.set_ylabel("episode return (of the last episode ended), higher is better")
    else:
        axis.set_yscale("log")
        axis.set_ylabel("cost (image distance / diagonal), log scale")
    axis.set_title(f"{task}: {name} while teaching ({SMOOTHING_SECONDS} s running mean; band: central 60%)",
                   fontsize=10)
    # Below the plot, so that it covers no curve and no reference line.
    axis.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=4, fontsize=8, frameon=False)

    taught = [v for v in summary["variants"] if v not in baselines]
    width = 0.8 / max(1, len(taught))
    factors = levels(metric)
    keys = [f"{factor:g}x_teacher" for factor in factors]
    for index, variant in enumerate(taught):
        figures = [summary["variants"][variant]["teacher_minutes_to"][key] for key in keys]
        x = np.arange(len(keys)) + (index - (len(taught) - 1) / 2) * width
        heights = [f["median"] if f["median"] is not None else 0.0 for f in figures]
        drawn = bars.bar(x, heights, width, label=variant)
        for position, f in zip(x, figures):
            if f["median"] is None:
                bars.plot(position, 0, marker="x", color=drawn.patches[0].get_facecolor(), markersize=8)
                bars.text(position, 0, f"not reached\n({f['sessions_reaching']} of {summary['sessions']})",
                          ha="center", va="bottom", fontsize=7, rotation=90)
    bars.set_xticks(np.arange(len(keys)), [f"{factor:g}x teacher {name}" for factor in factors])
    bars.set_ylabel("teacher minutes to reach (median of sessions)")
    bars.set_ylim(0, max(1.0, float(summary.get("minutes") or 1.0)))
    bars.set_title(f"human effort: teacher time to reach a {name} level", fontsize=10)
    if taught:
        bars.legend(loc="upper left", fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def summary_table(summary: dict) -> str:
    """The evaluation's figures as a short table for the terminal (summary.json has them all): the
    final cost, or for summary["metric"] 'return' the final return (higher is better)."""
    name = "return" if summary.get("metric") == "return" else "cost"
    digits = 1 if name == "return" else 4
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
    home_name = "home action" if name == "return" else "home pose"
    lines.append(f"references: teacher {number(teacher and teacher['median'])}, {home_name} "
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
    for axis, panel in zip(axes.flat, panels):
        for variant, curves in panel.curves.items():
            draw_median_curve(axis, variant, curves)
        draw_references(axis, panel.metric, panel.teacher, panel.home)
        if panel.metric == "cost":
            axis.set_yscale("log")
        axis.set_xlabel("teacher time [simulated min]")
        axis.set_ylabel("episode return (higher is better)" if panel.metric == "return" else "cost, log scale")
        axis.set_title(panel.title, fontsize=9)
        axis.legend(fontsize=7, loc="best")
    for axis in list(axes.flat)[len(panels):]:
        axis.set_visible(False)
    figure.suptitle(f"median over sessions of a {SMOOTHING_SECONDS} s running mean; band: central 60%", fontsize=9)
    figure.savefig(path, dpi=100)
    plt.close(figure)
