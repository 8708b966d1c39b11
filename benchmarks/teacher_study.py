"""The teacher study: D-COACH A, A with credit assignment and HG-DAgger on the reacher, 7 sessions
a point over 15 minutes, against each imperfection of the simulated teacher; then a table and a
figure with one panel per imperfection, every method on it.

    python -m benchmarks.teacher_study --out DIR [--only NAME ...] [--workers W] [--plan | --report-only]

Each part is one `tasks.sweep` folder under DIR (`benchmarks.studies`: resumable, `--plan` prints
the cost). Every session ends with 10 held-out episodes of its policy alone (`--held-out-episodes`),
the figure the methods are compared on: an HG-DAgger session's own costs include the steps the
teacher drove. DIR/report.md and DIR/teachers.png are written over what has finished.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from benchmarks.studies import Part, run_study
from dcoach.evaluation.figure import tidy_log_axis
from dcoach.variants import variant_spec

MINUTES = 15.0
HELD_OUT = ("--held-out-episodes", "10")
CREDIT = "credit-window=0,0.65"
CREDIT_START = ("--credit-start", "0.25")
"""A without and with credit assignment over 0.25-0.65 s: 5-95% of the human preset's delays (a
log-normal of median 0.4 s, sigma 0.3), not fitted to any one teacher of the study."""
DELAYS = "0,0.2,0.4,0.8"
PRESENT = ("--no-teacher-drives-late",)
"""HG-DAgger's late teacher driving with the present oracle action: only its taking over and
handing back are late (the idealisation the late driving is measured against)."""


def plan() -> list[Part]:
    """The study, the target's part first."""
    def part(name: str, variants: tuple[str, ...], *grid: str, extra: tuple[str, ...] = ()) -> Part:
        options = HELD_OUT + (CREDIT_START if CREDIT in grid else ()) + extra
        return Part(name, "reacher", variants, 0, grid=grid, options=options, minutes=MINUTES)
    # Windows nearer the fixed 0.4 s delay: what credit assignment gains when the delay is known.
    known = [part(f"delay-credit-{start}-{end}-A", ("A",), "teacher-delay=0.4", f"credit-window={end}",
                  extra=("--credit-start", start))
             for start, end in (("0.35", "0.45"), ("0.3", "0.5"))]
    return [part("delay-A", ("A",), f"teacher-delay={DELAYS}", CREDIT), *known,
            part("human-A", ("A",), "teacher-preset=human", CREDIT),
            part("human-hg-dagger", ("hg-dagger",), "teacher-preset=human"),
            part("delay-hg-dagger", ("hg-dagger",), f"teacher-delay={DELAYS}"),
            part("human-hg-dagger-present", ("hg-dagger",), "teacher-preset=human", extra=PRESENT),
            part("delay-hg-dagger-present", ("hg-dagger",), f"teacher-delay={DELAYS}", extra=PRESENT),
            part("flips-A", ("A",), "flip-probability=0.1,0.2,0.3"),
            part("one-dimension-A", ("A",), "teacher-one-dimension=true")]


@dataclass(frozen=True)
class Cell:
    """One method at one level of one imperfection: its sessions' figures."""

    part: str
    method: str
    level: str
    final: list[float]
    held_out: list[float]
    corrections: list[int]
    minutes_to_95: float | None

    def median(self, name: str) -> float | None:
        values = getattr(self, name)
        return float(np.median(values)) if values else None

    def band(self, name: str) -> tuple[float, float] | None:
        values = getattr(self, name)
        return (float(np.percentile(values, 20)), float(np.percentile(values, 80))) if values else None


def method_name(variant: str, agent: dict, teacher: dict) -> str:
    """'A', 'A + credit 0.25-0.65 s', 'HG-DAgger' or 'HG-DAgger, driving on the present', from a
    session's agent and teacher settings (a teacher saved without drives_late drove on the present)."""
    spec = variant_spec(variant)
    if spec.intervenes:
        return spec.title if teacher.get("drives_late", False) else f"{spec.title}, driving on the present"
    window = agent.get("credit_window", 0.0)
    return f"A + credit {agent['credit_start']:g}-{window:g} s" if window else "A"


IMPERFECTION = {"delay": "teacher-delay", "flips": "flip-probability", "one-dimension": "teacher-one-dimension",
                "human": "teacher-preset"}
"""Each panel's option (the part name's first word)."""


def panel_of(part: str) -> str:
    """'delay-A', 'delay-hg-dagger', 'delay-credit-0.3-0.5-A' -> 'delay': the imperfection a part sweeps."""
    return next(panel for panel in IMPERFECTION if part.startswith(panel))


def read_cells(folders: list[Path]) -> list[Cell]:
    """Every (part, method, level) of the finished sessions, with the sweep's minutes to 95%."""
    cells = []
    for folder in folders:
        option = IMPERFECTION[panel_of(folder.name)]
        m95 = {}
        if (folder / "sweep.csv").exists():
            for row in csv.DictReader((folder / "sweep.csv").open()):
                key = (row["variant"], row.get(option, ""), row.get("credit-window", ""))
                m95[key] = float(row["minutes_to_95_median"]) if row["minutes_to_95_median"] else None
        groups: dict[tuple[str, str], list[dict]] = {}
        speeds: dict[tuple[str, str], float | None] = {}
        for path in sorted((folder / "results").rglob("*.json")):
            result = json.loads(path.read_text())
            point, summary = result["point"], result["summary"]
            key = (method_name(result["variant"], summary["agent_config"], summary["settings"]["teacher"]),
                   point.get(option, ""))
            groups.setdefault(key, []).append(summary)
            speeds[key] = m95.get((result["variant"], point.get(option, ""), point.get("credit-window", "")))
        for (method, level), summaries in groups.items():
            cells.append(Cell(folder.name, method, level, [s["final_cost"] for s in summaries],
                              [s["held_out_cost"] for s in summaries if s.get("held_out_cost") is not None],
                              [s["corrections"] for s in summaries], speeds[(method, level)]))
    return cells


def panel_cells(cells: list[Cell], panel: str) -> dict[str, list[Cell]]:
    """A panel's cells by method, its level 0 (the ideal teacher) taken from the delay part for the
    methods the panel's own parts ran."""
    by_method: dict[str, dict[str, Cell]] = {}
    methods = {cell.method for cell in cells if panel_of(cell.part) == panel}
    for cell in cells:
        mine = panel_of(cell.part) == panel
        if mine or (panel_of(cell.part) == "delay" and cell.level == "0" and cell.method in methods):
            level = cell.level if mine else {"flips": "0", "one-dimension": "false",
                                                                     "human": "ideal", "delay": "0"}[panel]
            by_method.setdefault(cell.method, {})[level] = Cell(cell.part, cell.method, level, cell.final,
                                                                cell.held_out, cell.corrections, cell.minutes_to_95)
    return {method: [levels[level] for level in sorted(levels, key=_order)] for method, levels in by_method.items()}


def _order(level: str) -> tuple[int, float | str]:
    try:
        return (0, float(level))
    except ValueError:
        return (1, {"false": 0, "ideal": 0, "true": 1, "human": 1}.get(level, 2))


def _cell(value: float | None, digits: int = 4) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def markdown(cells: list[Cell]) -> str:
    lines = ["| imperfection | level | method | sessions | final cost | held-out cost (central 60%) | min to 95% "
             "| corrections or intervention steps |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for panel, option in IMPERFECTION.items():
        for method, row in panel_cells(cells, panel).items():
            for cell in row:
                band = cell.band("held_out")
                lines.append(f"| {option} | {cell.level} | {method} | {len(cell.final)} | {_cell(cell.median('final'))} "
                             f"| {_cell(cell.median('held_out'))} ({_cell(band[0]) if band else '-'}-"
                             f"{_cell(band[1]) if band else '-'}) | {_cell(cell.minutes_to_95, 1)} "
                             f"| {_cell(cell.median('corrections'), 0)} |")
    return "\n".join(lines)


def plot(path: Path, cells: list[Cell]) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    figure, axes = plt.subplots(1, len(IMPERFECTION), figsize=(4 * len(IMPERFECTION), 3.6), sharey=True)
    colours = {method: f"C{index}" for index, method in enumerate(sorted({cell.method for cell in cells}))}
    for axis, (panel, option) in zip(axes, IMPERFECTION.items()):
        for method, row in sorted(panel_cells(cells, panel).items()):
            row = [cell for cell in row if cell.held_out]
            if not row:
                continue
            x = np.arange(len(row)) if panel in ("one-dimension", "human") else [float(c.level) for c in row]
            median = [cell.median("held_out") for cell in row]
            bands = np.array([cell.band("held_out") for cell in row])
            axis.plot(x, median, marker="o", label=method, color=colours[method])
            axis.fill_between(x, bands[:, 0], bands[:, 1], alpha=0.2, color=colours[method])
            if panel in ("one-dimension", "human"):
                axis.set_xticks(x, [cell.level for cell in row])
        axis.set_title(f"--{option}")
        axis.set_yscale("log")
        axis.grid(True, alpha=0.3)
    tidy_log_axis(axes[0])  # the axes share y: one locator serves all
    axes[0].set_ylabel("held-out cost (median, central 60%)")
    handles = [plt.Line2D([], [], color=colour, marker="o", label=method) for method, colour in colours.items()]
    figure.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8)
    figure.suptitle("reacher, 15 min, 7 sessions a point")
    figure.tight_layout(rect=(0, 0.08, 1, 1))
    figure.savefig(path, dpi=110)
    plt.close(figure)


def plot_effort(path: Path, cells: list[Cell]) -> None:
    """Each session's held-out cost against its corrections (D-COACH) or intervention steps
    (HG-DAgger), with the ideal teacher and the human preset: the two methods on one axis of effort."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    figure, axis = plt.subplots(figsize=(9, 4.4))
    colours = {method: f"C{index}" for index, method in enumerate(sorted({cell.method for cell in cells}))}
    for cell in cells:
        ideal = panel_of(cell.part) == "delay" and cell.level == "0"
        if not (ideal or panel_of(cell.part) == "human") or len(cell.held_out) != len(cell.corrections):
            continue
        axis.scatter(cell.corrections, cell.held_out, marker="o" if ideal else "^", alpha=0.7, color=colours[cell.method],
                     label=f"{cell.method}, {'ideal' if ideal else 'human'} teacher")
    axis.set_xlabel("corrections, or steps the teacher drove, in 15 min")
    axis.set_ylabel("held-out cost, log scale")
    axis.set_yscale("log")
    tidy_log_axis(axis)
    axis.grid(True, alpha=0.3)
    figure.suptitle("reacher, 15 min: each session's teacher effort and its policy's held-out cost\n"
                    "(circles: the ideal teacher, delay 0; triangles: the human-like teacher; a colour a method)",
                    fontsize=9)
    if axis.get_legend_handles_labels()[0]:  # a study that has run neither part yet has no point
        axis.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1))  # beside the axes: no point under it
    else:
        axis.text(0.5, 0.5, "no finished session of the ideal or the human-like teacher yet", ha="center",
                  va="center", transform=axis.transAxes)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def report(out: Path, folders: list[Path]) -> None:
    cells = read_cells(folders)
    (out / "report.md").write_text("# The teacher study\n\n" + markdown(cells) + "\n")
    plot(out / "teachers.png", cells)
    plot_effort(out / "effort.png", cells)
    print(f"wrote {out / 'report.md'}, {out / 'teachers.png'} and {out / 'effort.png'}")


def main(argv: list[str] | None = None) -> None:
    run_study(plan(), __doc__.split("\n\n")[0], "python -m benchmarks.teacher_study", argv, report)


if __name__ == "__main__":
    main()
