"""Sessions beside other work: the real-time factor quiet and with CPU hogs on the machine.

    python -m benchmarks.under_load [--minutes 1] [--hogs 2] [--threads 1 2] [--emulator-minutes 0.5]

Runs a reacher session with the simulated teacher (`python -m tasks.reacher --teacher sim`) for each
PyTorch thread setting, quiet and with `--hogs` busy processes (pure Python loops, one core each),
and prints the real-time factors side by side. Then the emulator recipe of docs/real-arm.md, the
emulator and a real-backend session on one machine, with the hogs beside them: its real-time factor
and the control steps that overran their period. `--omp-active` adds runs with OpenMP's spinning
wait policy (`OMP_WAIT_POLICY=ACTIVE`), for comparison with the package's passive default.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

from dcoach.processes import child_process

ROOT = Path(__file__).resolve().parents[1]
HOG = "while True: pass"


@contextlib.contextmanager
def hogs(count: int) -> Iterator[None]:
    """`count` processes that each keep one core busy, for the duration of the block."""
    processes = [child_process([sys.executable, "-c", HOG]) for _ in range(count)]
    try:
        yield
    finally:
        for process in processes:
            process.kill()
            process.wait()


def session_env(omp_active: bool = False) -> dict[str, str]:
    env = dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT))
    if omp_active:
        env["OMP_WAIT_POLICY"] = "ACTIVE"
    return env


def teach(args: list[str], env: dict[str, str]) -> dict:
    """A reacher session of A (the full method, as docs/results/speed.md measured it) with `args`; its summary.json."""
    with tempfile.TemporaryDirectory() as scratch:
        subprocess.run([sys.executable, "-m", "tasks.reacher", "--teacher", "sim", "--variant", "A", "--quiet",
                        "--out", scratch, *args], cwd=ROOT, env=env, check=True, stdout=subprocess.DEVNULL)
        return json.loads((Path(scratch) / "summary.json").read_text())


def emulator_recipe(minutes: float, threads: int) -> dict:
    """The emulator and a real-backend session on this machine; the session's summary."""
    env = session_env()
    emulator = child_process([sys.executable, "-m", "tasks.emulate"], cwd=ROOT, env=env, stdout=subprocess.PIPE,
                                stderr=subprocess.DEVNULL, text=True)
    try:
        banner = emulator.stdout.readline()
        port, camera = banner.split("servos on ")[1].strip().split(", camera at ")
        return teach(["--minutes", str(minutes), "--backend", "real", "--port", port, "--camera", camera,
                      "--torch-threads", str(threads)], env)
    finally:
        emulator.send_signal(signal.SIGINT)
        emulator.wait(timeout=30)


def main() -> None:
    # in here: it loads torch
    from dcoach.session.cli_config import CompactRawDescriptionHelpFormatter, integer_in, number_above

    parser = argparse.ArgumentParser(prog="python -m benchmarks.under_load", description=__doc__,
                                     formatter_class=CompactRawDescriptionHelpFormatter)
    parser.add_argument("--minutes", type=number_above(0), default=1.0, metavar="X",
                        help="simulated minutes per session (default: %(default)s)")
    parser.add_argument("--hogs", type=integer_in(0), default=2, metavar="N",
                        help="busy processes beside the session (default: %(default)s)")
    parser.add_argument("--threads", type=integer_in(1), nargs="+", default=[1, 2], metavar="N",
                        help="PyTorch threads to try (default: 1 2)")
    parser.add_argument("--omp-active", action="store_true", help="also try OMP_WAIT_POLICY=ACTIVE")
    parser.add_argument("--emulator-minutes", type=number_above(0, inclusive=True), default=0.5, metavar="X",
                        help="real minutes of the emulator recipe, 0: skip it (default: %(default)s)")
    args = parser.parse_args()

    print(f"reacher, variant A, {args.minutes:g} simulated min; real-time factor quiet / with {args.hogs} hogs")
    policies = [False, True] if args.omp_active else [False]
    for omp_active in policies:
        for threads in args.threads:
            options = ["--minutes", str(args.minutes), "--torch-threads", str(threads)]
            quiet = teach(options, session_env(omp_active))["realtime_factor"]
            with hogs(args.hogs):
                loaded = teach(options, session_env(omp_active))["realtime_factor"]
            wait = "active" if omp_active else "passive"
            print(f"  {threads} thread(s), OpenMP wait {wait:<7}  quiet x{quiet:6.1f}   loaded x{loaded:6.1f}   "
                  f"loaded / quiet {loaded / quiet:.2f}", flush=True)
    if args.emulator_minutes > 0:
        for threads in args.threads:
            with hogs(args.hogs):
                summary = emulator_recipe(args.emulator_minutes, threads)
            timing = summary.get("pacing") or {}
            print(f"emulator recipe, {threads} thread(s), {args.hogs} hogs, {args.emulator_minutes:g} min: realtime "
                  f"x{summary['realtime_factor']:.3f}, overruns {summary['overruns']} of {summary['steps']} steps, "
                  f"worst step {timing.get('worst_step_ms', float('nan')):.0f} ms of "
                  f"{1e3 / summary['hz']:.0f}, behind by {timing.get('behind_s', float('nan')):.1f} s at the end",
                  flush=True)


if __name__ == "__main__":
    main()
