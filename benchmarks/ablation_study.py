"""The ablation study: A, B and C under both presets over 20 minutes, two seed sets of 7, on the
reacher, the pusher and the cluttered reacher, DDPG once per task, and the epsilon sweeps; then the
claims report.

    python -m benchmarks.ablation_study --out DIR [--only NAME ...] [--workers W] [--plan]

Each part is one `tasks.sweep` folder under DIR (resumable: run the same command again to continue
where it stopped, whatever stopped it); `--plan` prints the parts, their sessions and the machine
time they cost at the measured pace, without running anything. At the end `tasks.ablation` writes
DIR/report.md over every folder that has finished sessions.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from dcoach.evaluation.sweep import GridAxis, grid_points

CLUTTERED_EPSILON = {"tuned": "0.012", "paper": "0.0065"}
"""epsilon on the cluttered reacher: above the error B settles at there (tuned 0.009-0.013, paper
0.0048-0.0058 over minutes 2-10; each episode a new scene)."""
SESSION_WALL_MINUTES = 2.0
"""Wall minutes a 20-minute session takes on one core of this machine kind (measured: x10-x12)."""


@dataclass(frozen=True)
class Part:
    """One sweep of the study."""

    name: str
    """Its folder under the study's DIR."""
    task: str
    variants: tuple[str, ...]
    seed: int
    sessions: int = 7
    grid: tuple[str, ...] = ("preset=tuned,paper",)
    options: tuple[str, ...] = ()
    """Options for every session (after '--')."""
    minutes: float = 20.0

    @property
    def session_count(self) -> int:
        return len(grid_points([GridAxis.parse(axis) for axis in self.grid])) * len(self.variants) * self.sessions

    def command(self, out: Path, workers: int) -> list[str]:
        grid = [item for axis in self.grid for item in ("--grid", axis)]
        return [sys.executable, "-m", "tasks.sweep", "--task", self.task, "--variants", *self.variants,
                "--sessions", str(self.sessions), "--minutes", f"{self.minutes:g}", "--seed", str(self.seed),
                *grid, "--workers", str(workers), "--out", str(out / self.name),
                *(["--", *self.options] if self.options else [])]


def plan() -> list[Part]:
    """The study, most telling first: the first seed set of each part before the second."""
    epsilon = [Part("reacher-epsilon-tuned", "reacher", ("A",), 0, sessions=4,
                    grid=("preset=tuned", "ae-threshold=0.005,0.008,0.010")),
               # The chosen tuned epsilon over the whole first seed set: reacher-s0's tuned A ran at
               # 0.006, the default then, which froze one of its 7 sessions for 9% of the time.
               Part("reacher-epsilon-tuned-7", "reacher", ("A",), 0, grid=("preset=tuned", "ae-threshold=0.007")),
               Part("reacher-epsilon-paper", "reacher", ("A",), 0, sessions=4,
                    grid=("preset=paper", "ae-threshold=0.0035,0.005,0.007"))]
    parts = []
    for seed in (0, 100):
        parts += [Part(f"reacher-s{seed}", "reacher", ("A", "B", "C"), seed),
                  Part(f"pusher-s{seed}", "pusher", ("A", "B", "C"), seed)]
        if seed == 0:
            parts += epsilon
        parts += [Part(f"reacher-cluttered-{preset}-s{seed}", "reacher", ("A", "B", "C"), seed,
                       grid=(f"preset={preset}",), options=("--scene", "cluttered", "--ae-threshold", epsilon))
                  for preset, epsilon in CLUTTERED_EPSILON.items()]
    # DDPG learns from the env's reward alone: the plain scenes only (the baselines take no session options).
    parts += [Part(f"{task}-ddpg", task, ("ddpg",), 0, grid=()) for task in ("reacher", "pusher")]
    return parts


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.ablation_study", description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, required=True, help="the study's folder (one sweep folder per part)")
    parser.add_argument("--only", nargs="+", default=None, metavar="NAME", help="run only these parts")
    parser.add_argument("--workers", type=int, default=2, help="sessions in parallel (default: %(default)s)")
    parser.add_argument("--plan", action="store_true", help="print the parts and their cost, run nothing")
    args = parser.parse_args(argv)
    parts = plan()
    unknown = sorted(set(args.only or []) - {part.name for part in parts})
    if unknown:
        parser.error(f"unknown part(s) {', '.join(unknown)}; the parts: {', '.join(part.name for part in parts)}")
    chosen = [part for part in parts if args.only is None or part.name in args.only]
    total = sum(part.session_count for part in chosen)
    for part in chosen:
        hours = part.session_count * SESSION_WALL_MINUTES / args.workers / 60
        print(f"{part.name:<30} {part.session_count:4d} sessions  ~{hours:.1f} h on {args.workers} workers")
    print(f"{'in all':<30} {total:4d} sessions  ~{total * SESSION_WALL_MINUTES / args.workers / 60:.1f} h")
    if args.plan:
        return
    for part in chosen:
        print(f"\n== {part.name}: {' '.join(part.command(args.out, args.workers)[1:])}", flush=True)
        result = subprocess.run(part.command(args.out, args.workers))
        if result.returncode != 0:
            raise SystemExit(result.returncode)
    folders = [str(args.out / part.name) for part in parts if (args.out / part.name / "results").is_dir()]
    subprocess.run([sys.executable, "-m", "tasks.ablation", *folders, "--out", str(args.out / "report.md")], check=True)


if __name__ == "__main__":
    main()
