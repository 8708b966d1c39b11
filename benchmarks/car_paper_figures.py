"""The figure of the paper's set-up on Car Racing (docs/car-racing.md), from the published
`benchmarks.car_paper_study`: the paper's Fig. 5 drawn twice, each variant's mean return over its
sessions with the mean's 95% bootstrap interval as a band, against teacher minutes. Left, the policy
alone (its held-out curve, every 2 minutes); right, what the paper plotted, the session's own
episodes while the teacher corrects them (the taught curve, every 10 seconds).

    python -m benchmarks.car_paper_figures [--out docs/figures]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from benchmarks.car_paper_tables import CAR_PAPER_DATA, PAPER_PART
from benchmarks.published import PublishedSession, read_study
from benchmarks.published_tables import grouped
from dcoach.evaluation.figure import line_style
from dcoach.evaluation.spread import bootstrap_interval

ROOT = Path(__file__).resolve().parents[1]
FIGURE = "car-paper-set-up.png"


def mean_curve(curves: list[dict[float, float]]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(minutes (n,), mean (n,), the mean's 95% interval (2, n)) over the minutes every curve has."""
    common = sorted(set.intersection(*(set(curve) for curve in curves))) if curves else []
    stack = np.array([[curve[minute] for minute in common] for curve in curves]).reshape(len(curves), len(common))
    intervals = np.array([bootstrap_interval(stack[:, column]) for column in range(len(common))]).reshape(-1, 2).T
    return np.array(common), stack.mean(axis=0), intervals


def draw(sessions: list[PublishedSession], path: Path) -> None:
    """The two panels (policy alone, taught) of the paper set-up's sessions, a line a variant."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    variants = grouped(sessions, lambda session: session.variant)
    teacher = float(np.mean([session.figures["teacher"] for session in sessions]))
    figure, axes = plt.subplots(1, 2, figsize=(10.4, 4.2), sharey=True)
    for axis, curve_of, title in ((axes[0], lambda s: s.held_out, "the policy alone (held out)"),
                                  (axes[1], lambda s: s.taught, "the taught session (what the paper plotted)")):
        for index, (variant, members) in enumerate(sorted(variants.items())):
            minutes, mean, interval = mean_curve([curve_of(member) for member in members])
            if not len(minutes):
                continue
            style = line_style(index)
            if len(minutes) > 20:  # the taught curve's 120 points a session: a line, no markers
                style.pop("marker", None)
            line, = axis.plot(minutes, mean, label=f"{variant} (mean of {len(members)})", linewidth=1.4,
                              **{"markersize": 4, **style})
            axis.fill_between(minutes, interval[0], interval[1], alpha=0.15, color=line.get_color())
        axis.axhline(teacher, color="k", linestyle="--", label=f"the image teacher ({teacher:.0f})")
        axis.set_title(title, fontsize=9)
        axis.set_xlabel("teacher time [min at 20.5 steps a second]")
        axis.grid(alpha=0.3)
        axis.legend(fontsize=7, loc="lower right")
    axes[0].set_ylabel("return (mean, 95% interval)")
    figure.suptitle("Car Racing, the paper preset, taught by the shipped image policy", fontsize=10)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)
    plt.close(figure)


def paper_sessions(data: Path) -> list[PublishedSession]:
    """The published sessions of the paper's set-up (every seed set of `car-paper-policy`)."""
    return [session for session in read_study(data / CAR_PAPER_DATA) if session.part.startswith(PAPER_PART)]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.car_paper_figures", description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "figures", metavar="DIR",
                        help="where the PNG goes (default: docs/figures)")
    args = parser.parse_args(argv)
    sessions = paper_sessions(ROOT / "docs" / "data")
    path = args.out / FIGURE
    draw(sessions, path)
    print(f"wrote {path} ({len(sessions)} sessions)")


if __name__ == "__main__":
    main()
