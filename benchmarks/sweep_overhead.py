"""The sweep's overhead over running its sessions back to back on two workers, for each executor.

    python -m benchmarks.sweep_overhead [--sessions 4] [--minutes 10] [--workers 2]

The baseline runs the sessions with no executor at all: `--workers` plain processes, each running
its share of the sessions one after another in-process. Then the same sessions as a sweep (one
grid point) on `--executor local` and on `--executor ray`. Target: under 5% more wall time.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from dcoach.processes import child_process

ROOT = Path(__file__).resolve().parents[1]

BASELINE = """
import sys
from pathlib import Path
from dcoach.session.settings import UserLayer
from tasks.jobs import SessionJob, job_settings, run_session_job
out, minutes, seeds = Path(sys.argv[1]), float(sys.argv[2]), [int(s) for s in sys.argv[3:]]
for seed in seeds:
    settings = job_settings("reacher", "A", seed, minutes, UserLayer()).to_dict()
    run_session_job(SessionJob("reacher", "A", seed, minutes, out / f"A-{seed}", settings))
"""


def environment() -> dict[str, str]:
    return dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT))


def baseline(sessions: int, minutes: float, workers: int, out: Path) -> float:
    start = time.perf_counter()
    shares = [list(range(worker, sessions, workers)) for worker in range(workers)]
    processes = [child_process([sys.executable, "-c", BASELINE, str(out), str(minutes), *map(str, share)],
                                  cwd=ROOT, env=environment(), stdout=subprocess.DEVNULL) for share in shares if share]
    for process in processes:
        if process.wait() != 0:
            raise SystemExit("a baseline process failed")
    return time.perf_counter() - start


def swept(executor: str, sessions: int, minutes: float, workers: int, out: Path) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "tasks.sweep", "--task", "reacher", "--variants", "A", "--sessions",
                    str(sessions), "--minutes", str(minutes), "--workers", str(workers), "--executor", executor,
                    "--out", str(out)], cwd=ROOT, env=environment(), check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def main() -> None:
    # in here: it loads torch
    from dcoach.session.cli_config import CompactRawDescriptionHelpFormatter, integer_in, number_above

    parser = argparse.ArgumentParser(prog="python -m benchmarks.sweep_overhead", description=__doc__,
                                     formatter_class=CompactRawDescriptionHelpFormatter)
    parser.add_argument("--sessions", type=integer_in(1), default=4, metavar="N",
                        help="reacher sessions, run alone and as a sweep (default: %(default)s)")
    parser.add_argument("--minutes", type=number_above(0), default=10.0, metavar="X",
                        help="simulated minutes a session (default: %(default)s)")
    parser.add_argument("--workers", type=integer_in(1), default=2, metavar="N",
                        help="sessions in parallel (default: %(default)s)")
    parser.add_argument("--executors", nargs="+", default=["local", "ray"], metavar="EXECUTOR",
                        help="the sweep executors to time (default: local ray)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as scratch:
        base = baseline(args.sessions, args.minutes, args.workers, Path(scratch) / "baseline")
        print(f"{args.sessions} reacher sessions of {args.minutes:g} simulated min on {args.workers} workers: "
              f"back to back {base:.1f} s", flush=True)
        for executor in args.executors:
            wall = swept(executor, args.sessions, args.minutes, args.workers, Path(scratch) / executor)
            print(f"  sweep --executor {executor:<6} {wall:6.1f} s   overhead {100 * (wall / base - 1):+.1f}% "
                  f"(target < 5%)", flush=True)


if __name__ == "__main__":
    main()
