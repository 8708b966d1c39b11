"""Duckie Racing's speed: the environment step and its parts, and a short session of variant A.

    python -m benchmarks.duckie_speed [--minutes 1] [--variant A]

Targets: an environment step (physics, camera, metric, and the expert's action) under 2 ms; a
session at the task's 30 frames a second at least 3x faster than real time on 2 cores.
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import torch  # noqa: E402

from benchmarks.speed import report, time_session_parts, timed  # noqa: E402
from dcoach.session.cli_config import CompactRawDescriptionHelpFormatter  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.duckie_speed", description=__doc__,
                                     formatter_class=CompactRawDescriptionHelpFormatter)
    parser.add_argument("--minutes", type=float, default=1.0, metavar="X",
                        help="simulated minutes of the session (default: %(default)s)")
    parser.add_argument("--variant", default="A", help="the session's variant (default: %(default)s)")
    args = parser.parse_args()
    torch.set_num_threads(1)

    import mujoco

    from dcoach.duckie import DuckieRacingEnv, make_env
    from dcoach.duckie.scene import PHYSICS_STEPS_PER_FRAME
    from tasks.teach import run_teaching_command

    env = make_env()
    _, info = env.reset(seed=0)
    state = {"info": info}

    def env_step() -> None:
        _, _, terminated, truncated, state["info"] = env.step(state["info"]["teacher_action"])
        if terminated or truncated:
            _, state["info"] = env.reset(seed=1)

    print(f"environment (duckie, 64x64 grey observation; load average {os.getloadavg()[0]:.1f}):")
    report("env.step (physics + camera + metric + expert)", timed(env_step, 3000))
    report(f"  physics ({PHYSICS_STEPS_PER_FRAME} steps of {1e3 * env.model.opt.timestep:.3f} ms)",
           timed(lambda: mujoco.mj_step(env.model, env.data, nstep=PHYSICS_STEPS_PER_FRAME), 2000))
    report("  camera 64x64 grey", timed(env.observation, 2000))
    report("  metric (lane pose of gamma)", timed(lambda: env.curve.lane_pose(*env.robot_pose()), 2000))
    report("  expert action", timed(env.teacher_action, 2000))
    report("  full frame 160x120 (viewing only)", timed(lambda: env.camera_image(120, 160), 500))
    env.close()

    print(f"session (variant {args.variant}, 30 Hz, {args.minutes:g} simulated minutes, 1 PyTorch thread):")
    from dcoach import DCoachAgent
    from dcoach.teachers import SimulatedTeacher
    parts = {"agent.learn": (DCoachAgent, "learn"), "env.step": (DuckieRacingEnv, "step"),
             "agent.act": (DCoachAgent, "act"), "teacher.feedback": (SimulatedTeacher, "feedback")}
    with time_session_parts(parts) as totals:
        summary = run_teaching_command("duckie", ["--teacher", "sim", "--quiet", "--variant", args.variant,
                                                  "--torch-threads", "1", "--minutes", str(args.minutes)]).to_dict()
    steps = max(1, totals["steps"])
    for label in parts:
        print(f"  {label:<18} {1e3 * totals[label] / steps:6.3f} ms a session step")
    print(f"  full step with learning: p50 {summary['step_ms_p50']:.2f} ms, p99 {summary['step_ms_p99']:.2f} ms")
    print(f"  realtime factor x{summary['realtime_factor']:.1f} (target >= 3); load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
