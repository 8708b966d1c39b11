"""The real backend against the emulator: image cost against the exact cost, control-step I/O
times, and learning compared with the simulated backend for the same seed and minutes.

    python -m benchmarks.real_backend [--minutes 10] [--seed 0] [--poses 20]

1. Agreement: with the emulator in this process and a still object, the arm is put at `poses`
   random targets; at each, the distance between marker and object found by colour in the
   streamed frame is compared with the exact distance of their projections (target: within 3 px).
2. Learning: `python -m tasks.reacher --teacher sim` on the real backend (the emulator in its
   own process, as a user runs it; real time) and on the simulated one, same seed and minutes;
   the ratio of final costs (target: at most 1.5) and the real backend's step I/O p99.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from dcoach.processes import child_process

ROOT = Path(__file__).resolve().parents[1]


def agreement(poses: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """At `poses` still poses: |detected distance - exact distance| [px], and whether both the
    object and the marker were fully in view (no part hidden by the arm)."""
    from dcoach.arm.calibration import EXAMPLE_CALIBRATION, Calibration
    from dcoach.arm.emulator import ArmEmulator
    from dcoach.arm.real import RealBackend
    from dcoach.arm.vision import colour_mask
    from dcoach.arm.suite import reaching as reacher
    calibration = Calibration.load(EXAMPLE_CALIBRATION)
    rng = np.random.default_rng(seed)
    errors, areas = [], []
    with ArmEmulator(reacher.ReacherTask(reacher.ReacherConfig(object_speed=0.0))) as emulator:
        env = reacher.make_env(backend=lambda scene, height: RealBackend(
            scene, calibration, height, emulator.stream_url, emulator.port_path))
        env.reset(seed=seed)
        diagonal = np.hypot(*env.unwrapped.backend.full_frame().shape[:2])
        for _ in range(poses):
            action = rng.uniform(-0.9, 0.9, size=2).astype(np.float32)
            for _ in range(12):
                env.step(action)
            time.sleep(0.25)  # let the stream catch up with the still arm
            _, _, _, _, info = env.step(action)
            ee_px, object_px = emulator.exact_pixels()
            errors.append(abs(info["cost"] * diagonal - np.linalg.norm(ee_px - object_px)))
            frame = env.unwrapped.backend.full_frame()
            areas.append((colour_mask(frame, calibration.object_colour).sum(),
                          colour_mask(frame, calibration.marker_colour).sum()))
        env.close()
    areas = np.array(areas, dtype=float)
    # The flat disc keeps its area unless the arm hides part of it; the sphere's varies with where it is.
    in_view = areas[:, 0] >= 0.95 * areas[:, 0].max()
    return np.array(errors), in_view


def teach(args: list[str], out: Path) -> dict:
    """A reacher session of A (the full method, as the published ratio was measured) with `args`; its summary."""
    env = dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT))
    subprocess.run([sys.executable, "-m", "tasks.reacher", "--teacher", "sim", "--variant", "A", "--quiet",
                    "--torch-threads", "1", "--out", str(out), *args], cwd=ROOT, env=env, check=True)
    return json.loads((out / "summary.json").read_text())


def main() -> None:
    # in here: it loads torch
    from dcoach.session.cli_config import CompactRawDescriptionHelpFormatter, integer_in, number_above

    parser = argparse.ArgumentParser(prog="python -m benchmarks.real_backend", description=__doc__,
                                     formatter_class=CompactRawDescriptionHelpFormatter)
    parser.add_argument("--minutes", type=number_above(0), default=10.0, metavar="X",
                        help="teacher minutes of each learning session (default: %(default)s)")
    parser.add_argument("--seed", type=integer_in(0), default=0, metavar="N",
                        help="seed of the poses and of both sessions (default: %(default)s)")
    parser.add_argument("--poses", type=integer_in(1), default=20, metavar="N",
                        help="still poses for the agreement check (default: %(default)s)")
    args = parser.parse_args()

    errors, in_view = agreement(args.poses, args.seed)
    seen = errors[in_view]
    print(f"image cost vs exact cost at {len(errors)} still poses: |distance error| in the {len(seen)} poses with "
          f"object and marker fully in view: mean {seen.mean():.2f} px, max {seen.max():.2f} px (target: within 3 px: "
          f"{'met' if seen.max() <= 3 else 'NOT met'}); with the arm hiding part of one of them "
          f"({len(errors) - len(seen)} poses): max {errors[~in_view].max(initial=0):.2f} px", flush=True)

    env = dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT))
    emulator = child_process([sys.executable, "-m", "tasks.emulate", "--seed", str(args.seed)], cwd=ROOT, env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        banner = emulator.stdout.readline()
        port, camera = banner.split("servos on ")[1].strip().split(", camera at ")
        with tempfile.TemporaryDirectory() as scratch:
            common = ["--minutes", str(args.minutes), "--seed", str(args.seed)]
            real = teach([*common, "--backend", "real", "--port", port, "--camera", camera], Path(scratch) / "real")
            sim = teach(common, Path(scratch) / "sim")
    finally:
        emulator.send_signal(signal.SIGINT)
        emulator.wait(timeout=30)
    device = real["device"]
    ratio = real["final_cost"] / sim["final_cost"]
    print(f"learning, seed {args.seed}, {args.minutes:g} min: real backend final cost {real['final_cost']:.4f} "
          f"({real['corrections']} corrections), sim backend {sim['final_cost']:.4f}; ratio {ratio:.2f} "
          f"(target <= 1.5: {'met' if ratio <= 1.5 else 'NOT met'})")
    print(f"real backend control step: I/O (sync write + sync read + frame + detection) p50 {device['io_ms_p50']:.1f} ms, "
          f"p99 {device['io_ms_p99']:.1f} ms of a {1e3 / real['hz']:.0f} ms period; whole step p99 "
          f"{real['step_ms_p99']:.1f} ms (it includes the wait for the period); overruns of the period: "
          f"realtime x{real['realtime_factor']:.3f}; bus timeouts {device['bus_timeouts']}, corrupt "
          f"{device['bus_corrupt_packets']}, marker unseen {device['marker_missed']}, object unseen "
          f"{device['object_missed']} steps, {device['frames_read']} frames read")


if __name__ == "__main__":
    main()
