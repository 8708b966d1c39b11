"""The evaluation's figure (curves.png) and its short table for the terminal."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dcoach.evaluation.metrics import COST_LEVELS, SMOOTHING_SECONDS, trailing_mean


def plot_curves(path: Path, task: str, curves: dict, summary: dict, baselines: tuple[str, ...] = ()) -> None:
    """The cost curves (left: the median over sessions, as the summary's figures, with the central
    60% as a band) and the teacher minutes to reach the COST_LEVELS (right, for the variants not in
    `baselines`; a level that the median session never reached gets no bar but a mark saying so)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    figure, (axis, bars) = plt.subplots(1, 2, figsize=(13, 5.5), gridspec_kw={"width_ratios": [3, 2]})
    for variant in summary["variants"]:
        series = [(seconds, costs) for (v, _), (seconds, costs) in sorted(curves.items()) if v == variant]
        # Sessions of a variant share their time axis (a demonstration of the same length).
        common = series[0][0]
        for seconds, _ in series[1:]:
            common = np.intersect1d(common, seconds)
        stack = np.stack([trailing_mean(costs[np.isin(seconds, common)], SMOOTHING_SECONDS)
                          for seconds, costs in series])
        minutes = common / 60.0
        axis.plot(minutes, np.median(stack, axis=0), label=f"{variant} (median of {len(series)})")
        axis.fill_between(minutes, np.percentile(stack, 20, axis=0), np.percentile(stack, 80, axis=0), alpha=0.2)
    axis.axhline(summary["teacher_cost"]["median"], color="k", linestyle="--", label="teacher")
    axis.axhline(summary["home_cost"]["median"], color="grey", linestyle=":", label="home pose")
    axis.set_yscale("log")
    after = " (basic: after its demonstration)" if "basic" in summary["variants"] else ""
    axis.set_xlabel(f"teacher time [simulated min]{after}")
    axis.set_ylabel("cost (image distance / diagonal), log scale")
    axis.set_title(f"{task}: cost while teaching ({SMOOTHING_SECONDS} s running mean; band: central 60%)",
                   fontsize=10)
    # Below the plot, so that it covers no curve and no reference line.
    axis.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=4, fontsize=8, frameon=False)

    taught = [v for v in summary["variants"] if v not in baselines]
    width = 0.8 / max(1, len(taught))
    levels = [f"{factor:g}x_teacher" for factor in COST_LEVELS]
    for index, variant in enumerate(taught):
        figures = [summary["variants"][variant]["teacher_minutes_to"][level] for level in levels]
        x = np.arange(len(levels)) + (index - (len(taught) - 1) / 2) * width
        heights = [f["median"] if f["median"] is not None else 0.0 for f in figures]
        drawn = bars.bar(x, heights, width, label=variant)
        for position, f in zip(x, figures):
            if f["median"] is None:
                bars.plot(position, 0, marker="x", color=drawn.patches[0].get_facecolor(), markersize=8)
                bars.text(position, 0, f"not reached\n({f['sessions_reaching']} of {summary['sessions']})",
                          ha="center", va="bottom", fontsize=7, rotation=90)
    bars.set_xticks(np.arange(len(levels)), [f"{factor:g}x teacher cost" for factor in COST_LEVELS])
    bars.set_ylabel("teacher minutes to reach (median of sessions)")
    bars.set_ylim(0, max(1.0, float(summary.get("minutes") or 1.0)))
    bars.set_title("human effort: teacher time to reach a cost level", fontsize=10)
    if taught:
        bars.legend(loc="upper left", fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def summary_table(summary: dict) -> str:
    """The evaluation's figures as a short table for the terminal (summary.json has them all)."""
    has_success = any("success_rate" in entry for entry in summary["variants"].values())
    has_freezing = any("frozen_fraction" in entry for entry in summary["variants"].values())
    header = f"{'variant':<9}{'final cost':>11}  {'central 60%':<17}{'min to 95%':>11}" + (
        f"{'success':>9}" if has_success else "") + (f"{'frozen':>8}" if has_freezing else "")
    lines = [header]
    for variant, entry in summary["variants"].items():
        final, speed = entry["final_cost"], entry["minutes_to_95_percent"]
        line = (f"{variant:<9}{final['median']:>11.4f}  {final['low']:.4f}-{final['high']:<10.4f}"
                f"{'-' if speed is None else format(speed['median'], '.1f'):>11}")
        if has_success:
            rate = entry.get("success_rate")
            line += f"{'-' if rate is None else format(rate['median'], '.2f'):>9}"
        if has_freezing:
            frozen = entry.get("frozen_fraction") if entry.get("sessions_never_frozen", 1) < entry["sessions"] else None
            line += f"{'-' if frozen is None else format(frozen['median'], '.0%'):>8}"
        lines.append(line)
    lines.append(f"references: teacher {summary['teacher_cost']['median']:.4f}, home pose "
                 f"{summary['home_cost']['median']:.4f}; {summary['sessions']} sessions a variant of "
                 f"{summary['minutes']:g} min, {summary['wall_s']:.0f} s wall")
    return "\n".join(lines)
