"""Long studies as parts, each one resumable `tasks.sweep` folder under the study's folder.

A study module lists its parts (`Part`) and calls `run_study`, which gives it the command line
`--out DIR [--only NAME ...] [--workers W] [--plan]`: `--plan` prints the parts, their sessions, how
many have finished in DIR and the machine time the rest costs at the measured pace, without running
anything; running the same command again continues where it stopped, whatever stopped it. Every run ends by writing
DIR/sessions.csv (each finished session's figures, a row each) and the study's report.
"""

from __future__ import annotations

import json
import shlex
import signal
import subprocess
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from dcoach.errors import CheckpointError, ConfigError
from dcoach.evaluation.grid import GridAxis, Point, grid_points
from dcoach.evaluation.sweep import SweepFolder
from dcoach.processes import child_process
from dcoach.session.cli_config import CommandParser, folder_path, integer_in

if TYPE_CHECKING:
    from tasks.batch import SweepRequest

SESSION_WALL_MINUTES_PER_SIM_MINUTE = 0.1
"""Wall minutes a simulated minute of a reacher session takes on one core of this machine kind
(measured: x10-x12 real time)."""
ARM_DDPG_PACE = 0.75
"""The same for a DDPG session on an arm task (x1.3 real time: a minute of the reacher in 45 s
beside two study sessions on 2 cores)."""

AS_PUBLISHED: dict[str, dict[str, str]] = {"reacher": {"random-shift": "0", "replay-interval": "5"}}
"""By task, the tuned learner settings (AgentConfig's, by option) its studies were published with
before its tuned default changed them: the reacher's took DrQ's random shift and a batch update
every step after they ran (docs/presets.md#the-reachers-tuned-variant). A part of tuned sessions
pins each it does not name itself, so that it reruns as published; a part that runs the paper
preset as well pins none (the pins would change its paper sessions): its tuned sessions rerun at
today's default."""


@dataclass(frozen=True)
class Part:
    """One sweep of a study."""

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
    pace: float = SESSION_WALL_MINUTES_PER_SIM_MINUTE
    """Wall minutes a simulated minute of its sessions takes on one core (for --plan)."""
    teacher: str = "sim"
    """Who teaches its sessions (tasks.sweep --teacher: sim, or policy[:PATH])."""

    @property
    def points(self) -> list[Point]:
        """Its grid's points (one of no option without a grid)."""
        return grid_points([GridAxis.parse(axis) for axis in self.grid])

    @property
    def session_count(self) -> int:
        return len(self.points) * len(self.variants) * self.sessions

    @property
    def wall_minutes(self) -> float:
        """Machine time on one core [min] at the measured pace."""
        return self.session_count * self.minutes * self.pace

    @property
    def session_options(self) -> tuple[str, ...]:
        """Options for every session: its own, then its pins of `AS_PUBLISHED`."""
        return (*self.options, *(item for name, value in self.pins().items() for item in (f"--{name}", value)))

    def pins(self) -> dict[str, str]:
        """The settings of `AS_PUBLISHED` it pins: none if it runs the paper preset or baselines alone
        (which take no learner's settings), else those it names in neither its grid nor its options."""
        from tasks.jobs import BASELINES
        presets = {value for point in self.points for option, value in point.values if option == "preset"}
        if "paper" in presets or all(variant in BASELINES for variant in self.variants):
            return {}
        named = {GridAxis.parse(axis).option for axis in self.grid} | {
            token.removeprefix("--") for token in self.options if token.startswith("--")}
        return {name: value for name, value in AS_PUBLISHED.get(self.task, {}).items() if name not in named}

    def finished_count(self, out: Path) -> int:
        """How many of its sessions have finished in the study folder `out`."""
        return self.session_count - len(SweepFolder(out / self.name).unfinished(self.points, list(self.variants),
                                                                                 self.sessions))

    def sweep_request(self, out: Path, workers: int) -> "SweepRequest":
        """Its sweep, in the study folder `out` on `workers` processes."""
        from tasks.jobs import check_batch
        from tasks.batch import SweepRequest
        return SweepRequest(self.task, out / self.name, self.variants, self.grid, self.sessions, self.minutes,
                            workers=workers, teacher=check_batch(self.task, self.variants, self.teacher),
                            seed=self.seed, session_options=self.session_options)

    def command_line(self, out: Path, workers: int) -> str:
        """The command that runs its sweep alone (for people: the study runs it without one)."""
        grid = [item for axis in self.grid for item in ("--grid", axis)]
        return shlex.join(["python", "-m", "tasks.sweep", "--task", self.task, "--variants", *self.variants,
                           "--sessions", str(self.sessions), "--minutes", f"{self.minutes:g}", "--seed", str(self.seed),
                           *grid, *(["--teacher", self.teacher] if self.teacher != "sim" else []),
                           "--workers", str(workers), "--out", str(out / self.name),
                           *(["--", *self.session_options] if self.session_options else [])])


def run_study(parts: Sequence[Part], description: str, prog: str, argv: list[str] | None = None,
              report: Callable[[Path, list[Path]], None] | None = None) -> None:
    """Parse the study's command line, print its plan, run the chosen parts in order, then call
    report(DIR, the folders of the parts that have finished sessions)."""
    parser = CommandParser(prog=prog, description=description,
                           short_usage="--out DIR [--only NAME ...] [--workers W] [--plan | --report-only]")
    parser.add_argument("--out", type=folder_path, required=True, help="the study's folder (one sweep folder per part)")
    parser.add_argument("--only", nargs="+", default=None, metavar="NAME", help="run only these parts")
    parser.add_argument("--workers", type=integer_in(1), default=2, help="sessions in parallel (default: %(default)s)")
    parser.add_argument("--plan", action="store_true", help="print the parts and their cost, run nothing")
    parser.add_argument("--report-only", action="store_true", help="run nothing, write the report of what is done")
    args = parser.parse_args(argv)
    unknown = sorted(set(args.only or []) - {part.name for part in parts})
    if unknown:
        parser.error(f"unknown part(s) {', '.join(unknown)}; the parts: {', '.join(part.name for part in parts)}")
    chosen = [part for part in parts if args.only is None or part.name in args.only]
    if args.report_only and not finished_folders(parts, args.out):
        parser.error(f"--report-only: no session of this study has finished in {args.out} yet, so there is nothing "
                     f"to report; run the study first: {prog} --out {args.out} (--plan prints what it costs)")
    done = {part.name: part.finished_count(args.out) for part in chosen}

    def hours_left(part: Part) -> float:
        return part.wall_minutes * (1 - done[part.name] / part.session_count) / args.workers / 60
    width = max(len(part.name) for part in chosen)
    for part in chosen:
        print(f"{part.name:<{width}} {part.session_count:4d} sessions {done[part.name]:4d} done  ~{hours_left(part):.1f} h "
              f"left on {args.workers} workers")
    print(f"{'in all':<{width}} {sum(part.session_count for part in chosen):4d} sessions {sum(done.values()):4d} done  "
          f"~{sum(map(hours_left, chosen)):.1f} h left")
    if args.plan:
        return
    if not args.report_only:
        for part in chosen:
            try:
                request = part.sweep_request(args.out, args.workers)
            except (ConfigError, CheckpointError) as error:
                parser.error(f"part {part.name}: {error}")
            print(f"\n== {part.name}: {part.command_line(args.out, args.workers)}", flush=True)
            returncode = run_part(request)
            if returncode != 0:
                raise SystemExit(returncode)
    folders = finished_folders(parts, args.out)
    write_sessions_csv(args.out / "sessions.csv", folders)
    if report is not None:
        report(args.out, folders)


def finished_folders(parts: Sequence[Part], out: Path) -> list[Path]:
    """The sweep folders of the parts that have finished sessions in the study folder `out`."""
    return [out / part.name for part in parts if SweepFolder(out / part.name).finished()]


STOP_HINT = "run the same command again to continue the study"


def run_part(request: "SweepRequest") -> int:
    """Run one part's sweep to its end, in a child process handed the request (`part_child`), and
    return its exit code. A SIGTERM or SIGHUP to the study is
    passed on to the sweep, which stops its sessions, and the study waits for it: stopping the study
    never leaves its sweep running on (and a study that dies, SIGKILL, takes its sweep with it).
    Once stopped (SIGTERM, SIGHUP, or Ctrl-C, which reaches both from the terminal) it returns 143,
    129 or 130, whatever the sweep ended with, so no further part starts. A sweep killed by a
    signal returns 128 + its number."""
    child: subprocess.Popen | None = None
    stopped: list[int] = []

    def forward(signum: int, frame) -> None:
        stopped.append(signum)
        if child is not None and child.poll() is None:
            child.send_signal(signum)
    # before the sweep starts: no signal falls between
    previous = {number: signal.signal(number, forward) for number in (signal.SIGTERM, signal.SIGHUP)}
    try:
        child = child_process([sys.executable, "-m", "benchmarks.studies"], stdin=subprocess.PIPE, text=True)
        child.stdin.write(json.dumps(request.to_dict()))
        child.stdin.close()
        if stopped:  # it came while the sweep was starting
            child.send_signal(stopped[0])
        try:
            code = child.wait()
        except KeyboardInterrupt:  # the sweep has it too: wait for it to stop its sessions
            stopped.append(signal.SIGINT)
            code = child.wait()
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
    if stopped:
        print(f"\nstopped ({signal.Signals(stopped[0]).name}); {STOP_HINT}", flush=True)
        return 128 + stopped[0]
    return 128 - code if code < 0 else code


SESSION_COLUMNS = ("final_cost", "final_return", "held_out_cost", "held_out_return", "teacher_cost", "teacher_return",
                   "corrections", "frozen_fraction", "first_frozen_minutes", "unfreezes", "realtime_factor")
"""A finished session's figures in DIR/sessions.csv (its summary's fields of these names)."""


def write_sessions_csv(path: Path, folders: list[Path]) -> int:
    """Every finished session of the parts' sweep folders, a row each (part, point, variant, seed,
    the commit it ran and its figures): the study's raw data, small enough to keep with the
    results. Returns the number of rows."""
    import csv
    rows = []
    for folder in folders:
        for session in SweepFolder(folder).finished():
            summary = session.summary.to_dict()  # the fields as this version names them
            rows.append([folder.name, session.point.label, session.variant, summary["seed"], session.code_version,
                         *("" if summary.get(column) is None else summary[column] for column in SESSION_COLUMNS)])
    with open(path, "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(["part", "point", "variant", "seed", "code", *SESSION_COLUMNS])
        writer.writerows(rows)
    return len(rows)


def part_child() -> None:
    """A part's sweep in the child process `run_part` starts: its request is the JSON on stdin."""
    from tasks.batch import SweepRequest
    from tasks.sweep import run_or_exit
    prog = "python -m tasks.sweep"

    def refuse(message: str):
        print(f"{prog}: error: {message}", file=sys.stderr)
        raise SystemExit(2)
    run_or_exit(SweepRequest.from_dict(json.loads(sys.stdin.read())), refuse, prog)


if __name__ == "__main__":
    part_child()
