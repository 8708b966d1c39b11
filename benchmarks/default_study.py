"""The tuned default's freezing: A on the reacher at the epsilons and windows that freeze late,
against B, two seed sets of 7 over 10 minutes (the default command's length), every session
scored by 10 held-out episodes of its policy alone; then the chosen default against B on seeds
that chose nothing.

    python -m benchmarks.default_study --out DIR [--only NAME ...] [--workers W] [--plan | --report-only]
    python -m benchmarks.default_study --table CSV      # the docs' table from a published sessions.csv

Each part is one `tasks.sweep` folder under DIR (`benchmarks.studies`: resumable, `--plan` prints
the cost). DIR/report.md is written over what has finished, from DIR/sessions.csv, by the same
function that writes docs/presets-study.md's table from docs/data.
"""

from __future__ import annotations

import csv
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from benchmarks.studies import Part, run_study
from dcoach.evaluation.spread import bootstrap_interval

MINUTES = 10.0
"""The default command's teacher time (tasks.reacher --minutes)."""
HELD_OUT = ("--held-out-episodes", "10")
CANDIDATES = ("ae-threshold=0.005", "ae-window=10,50")
"""At B's settled error on the reacher (tuned: 0.0044 at minutes 5-10, 0.0058 at 3), where A
freezes from minute 5 or so (0.007, the ablation's tuned epsilon, froze it from minute 2; 0.004
froze no session of seed 0 in 10 minutes: it is B), with the tuned window of 10 batch updates
and the reference's 50 (fewer unfreezes)."""
CHOSEN = ("ae-threshold=0.005", "ae-window=50")
"""The candidate the first seed set chose (the windows were level there; 50 unfroze less often),
pinned so that the second seed set measures it whatever the default is."""
PREVIOUS = ("ae-threshold=0.007", "ae-window=10")
"""The tuned default before: chosen so that A froze at least half of every session (for the ablation)."""
CHECK_SEED = 200
"""The seed set the chosen default is checked on: neither of the sets it was chosen on."""


def plan() -> list[Part]:
    """The candidates and B on the first seed set, the chosen one and B on the second, then A at the
    registry's tuned freezing (the default command's when A was the reacher's default), B and the
    previous default on unseen seeds."""
    parts = []
    for seed, grid in ((0, CANDIDATES), (100, CHOSEN)):
        parts += [Part(f"tuned-freezing-s{seed}", "reacher", ("A",), seed, grid=grid, options=HELD_OUT,
                       minutes=MINUTES),
                  Part(f"tuned-freezing-b-s{seed}", "reacher", ("B",), seed, grid=(), options=HELD_OUT,
                       minutes=MINUTES)]
    parts += [Part(f"default-s{CHECK_SEED}", "reacher", ("A", "B"), CHECK_SEED, grid=(), options=HELD_OUT,
                   minutes=MINUTES),
              Part(f"previous-default-s{CHECK_SEED}", "reacher", ("A",), CHECK_SEED, grid=PREVIOUS, options=HELD_OUT,
                   minutes=MINUTES)]
    return parts


def _float(text: str) -> float | None:
    return float(text) if text not in ("", None) else None


def read_rows(path: Path) -> dict[tuple[str, str, str], list[dict[str, float | None]]]:
    """A sessions.csv's finished sessions, grouped by (part, point, variant)."""
    groups: dict[tuple[str, str, str], list[dict[str, float | None]]] = defaultdict(list)
    with open(path, newline="") as stream:
        for row in csv.DictReader(stream):
            groups[(row["part"], row["point"], row["variant"])].append(
                {name: _float(row[name]) for name in ("final_cost", "held_out_cost", "teacher_cost",
                                                      "frozen_fraction", "first_frozen_minutes")})
    return groups


def _figure(values: np.ndarray) -> str:
    """'median [90% interval] / mean [90% interval]' of per-session ratios."""
    if len(values) == 0:
        return "-"
    low, high = bootstrap_interval(values, np.median, confidence=0.9)
    mean_low, mean_high = bootstrap_interval(values, np.mean, confidence=0.9)
    return (f"{np.median(values):.2f} [{low:.2f}-{high:.2f}] / "
            f"{np.mean(values):.2f} [{mean_low:.2f}-{mean_high:.2f}]")


def table(path: Path) -> str:
    """The study's table: per part, point and variant, the held-out and the taught cost against the
    teacher's (per session, then median and mean, each with its 90% bootstrap interval), and how
    long A was frozen."""
    lines = ["| part | point | variant | sessions | held out / teacher: median / mean | taught / teacher: median / "
             "mean | frozen (median) | first frozen [min] |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for (part, point, variant), rows in read_rows(path).items():
        def ratios(name: str) -> np.ndarray:
            return np.array([row[name] / row["teacher_cost"] for row in rows if row[name] is not None])
        frozen = [row["frozen_fraction"] for row in rows if row["frozen_fraction"] is not None]
        first = [row["first_frozen_minutes"] for row in rows if row["first_frozen_minutes"] is not None]
        lines.append(f"| {part} | {point or 'defaults'} | {variant} | {len(rows)} | {_figure(ratios('held_out_cost'))} | "
                     f"{_figure(ratios('final_cost'))} | {f'{np.median(frozen):.0%}' if frozen else '-'} | "
                     f"{f'{np.median(first):.1f}' if first else '-'} |")
    return "\n".join(lines) + "\n"


def report(out: Path, folders: list[Path]) -> None:
    (out / "report.md").write_text("# The tuned default's freezing\n\n" + table(out / "sessions.csv"))
    print(f"wrote {out / 'report.md'}")


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--table"]:
        if len(argv) != 2 or not Path(argv[1]).is_file():
            raise SystemExit("usage: python -m benchmarks.default_study --table SESSIONS_CSV (an existing file)")
        sys.stdout.write(table(Path(argv[1])))
        return
    run_study(plan(), __doc__.split("\n\n")[0], "python -m benchmarks.default_study", argv, report)


if __name__ == "__main__":
    main()
