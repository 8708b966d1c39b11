"""The methods study's figures (docs/methods.md), from its published parts: one a task, a panel for
each seed set and teacher, each variant's held-out curve (the policy alone) as its median over the
sessions with the central 60% as a band, against teacher minutes, relative to each session's
teacher (its cost over the teacher's, or its return as a share of the expert's).

    python -m benchmarks.methods_figures [--out docs/figures]
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from pathlib import Path

import numpy as np

from benchmarks.methods_table import IDEAL, by_part, method_of, methods_sessions, seeds_of, teacher_of
from benchmarks.published import PublishedSession
from dcoach.evaluation.figure import line_style, tidy_log_axis
from dcoach.evaluation.variant_figures import REACH_FACTORS
from dcoach.registry import TASKS
from dcoach.scoring import metric_named

ROOT = Path(__file__).resolve().parents[1]
PANELS_A_ROW = 3
"""Panels side by side before the figure starts another row."""


def relative_curve(session: PublishedSession) -> tuple[np.ndarray, np.ndarray]:
    """(minutes (n,), held-out figure / the session's teacher's (n,)); empty without a teacher."""
    teacher = session.figures.get("teacher")
    points = sorted(session.held_out.items())
    if not teacher or not points:
        return np.zeros(0), np.zeros(0)
    return np.array([minute for minute, _ in points]), np.array([value for _, value in points]) / teacher


def draw_task(task: str, sessions: list[PublishedSession], path: Path) -> None:
    """One figure of `task`'s sessions: a panel per (seed set, teacher), a line per variant and its
    part's learner settings (the parts of one seed set and teacher share a panel)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels: dict[tuple[str, str], dict[str, list[PublishedSession]]] = defaultdict(lambda: defaultdict(list))
    for members in by_part(sessions).values():
        for session in members:
            panels[(teacher_of(session.point), seeds_of(members))][method_of(session)].append(session)
    metric = metric_named(sessions[0].metric)
    columns = min(PANELS_A_ROW, len(panels))
    rows = -(-len(panels) // columns)
    figure, axes = plt.subplots(rows, columns, figsize=(5.2 * columns, 4.2 * rows), squeeze=False, sharey=True)
    for axis in axes.flat[len(panels):]:
        axis.set_visible(False)
    order = sorted(panels.items(), key=lambda item: (item[0][0] != IDEAL, item[0]))  # the ideal teacher's first
    for axis, ((teacher, seeds), variants) in zip(axes.flat, order):
        for index, (variant, members) in enumerate(variants.items()):
            curves = [relative_curve(member) for member in members]
            common = sorted(set.intersection(*(set(minutes.tolist()) for minutes, _ in curves)))
            if not common:
                continue
            stack = np.stack([values[np.isin(minutes, common)] for minutes, values in curves])
            line, = axis.plot(common, np.median(stack, axis=0), label=f"{variant} (median of {len(members)})",
                              linewidth=1.6, **{"markersize": 5, **line_style(index)})
            axis.fill_between(common, np.percentile(stack, 20, axis=0), np.percentile(stack, 80, axis=0),
                              alpha=0.12, color=line.get_color())
        if metric.higher_is_better:
            axis.axhline(1.0, color="k", linestyle="--", label="the expert")
        else:
            for factor, style in zip(REACH_FACTORS, (":", "-.")):
                axis.axhline(factor, color="grey", linestyle=style, label=f"{factor:g}x the teacher")
            axis.axhline(1.0, color="k", linestyle="--", label="the teacher")
            axis.set_yscale("log")
        axis.set_title(f"{task}, seeds {seeds}, teacher: {teacher}", fontsize=9)
        axis.set_xlabel("teacher time [simulated min]")
        axis.grid(alpha=0.3)
        axis.legend(fontsize=7)
    for axis in axes[:, 0]:
        axis.set_ylabel("held-out return / expert's" if metric.higher_is_better else "held-out cost / teacher's, log scale")
    if not metric.higher_is_better:
        tidy_log_axis(axes[0][0])
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)
    plt.close(figure)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.methods_figures", description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "figures", metavar="DIR",
                        help="where the PNGs go (default: docs/figures)")
    args = parser.parse_args(argv)
    sessions = methods_sessions(ROOT / "docs" / "data")
    for task in TASKS:
        of_task = [session for session in sessions if session.figures["task"] == task]
        if of_task:
            path = args.out / f"methods-{task}.png"
            draw_task(task, of_task, path)
            print(f"wrote {path} ({len(of_task)} sessions)")


if __name__ == "__main__":
    main()
