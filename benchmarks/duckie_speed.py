"""Duckie Racing's speed: the environment step and its parts, and a short session of variant A.

    python -m benchmarks.duckie_speed [--minutes 1] [--variant A]
    python -m benchmarks.duckie_speed --learner-cost duckie car_racing reacher [--minutes 0.5]

Targets: an environment step (physics, camera, metric, and the expert's action) under 2 ms; a
session at the task's 30 frames a second at least 3x faster than real time on 2 cores.

`--learner-cost TASK ...` runs a session of each task instead (seed 0, the simulated teacher) and
prints what its learner costs in CPU time, which the machine's load changes less than the wall
time: updates a frame and a simulated second, CPU per update, the learner's, `act`'s and the whole
step's CPU a frame, and the speed on CPU time (simulated seconds per CPU second of the steps).
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import os
import time
from collections.abc import Iterator

os.environ.setdefault("MUJOCO_GL", "egl")

import torch  # noqa: E402

from benchmarks.speed import report, time_session_parts, timed  # noqa: E402
from dcoach.registry import TASKS  # noqa: E402
from dcoach.session.cli_config import CompactRawDescriptionHelpFormatter, number_above  # noqa: E402


@contextlib.contextmanager
def cpu_totals(parts: dict[str, tuple[type, str]]) -> Iterator[dict[str, float]]:
    """Within the block, total the thread CPU time [s] and the calls of each method `parts[label] =
    (class, name)`: the yielded dict maps label to seconds and label + ' calls' to calls."""
    totals: dict[str, float] = {}
    originals = {label: getattr(cls, name) for label, (cls, name) in parts.items()}

    def timing(label: str, method):
        @functools.wraps(method)
        def wrapper(*args, **kwargs):
            start = time.thread_time()
            try:
                return method(*args, **kwargs)
            finally:
                totals[label] = totals.get(label, 0.0) + time.thread_time() - start
                totals[f"{label} calls"] = totals.get(f"{label} calls", 0) + 1
        return wrapper

    for label, (cls, name) in parts.items():
        setattr(cls, name, timing(label, originals[label]))
    try:
        yield totals
    finally:
        for label, (cls, name) in parts.items():
            setattr(cls, name, originals[label])


def learner_cost(task: str, minutes: float, variant: str) -> str:
    """One line of what a session of `task` (variant, seed 0, simulated teacher) costs in CPU time."""
    from dcoach import DCoachAgent
    from dcoach.session.loop import TeachingSession
    from tasks.teach import run_teaching_command
    parts = {"step": (TeachingSession, "step"), "learn": (DCoachAgent, "learn"), "update": (DCoachAgent, "_update"),
             "act": (DCoachAgent, "act")}
    with cpu_totals(parts) as totals:
        summary = run_teaching_command(task, ["--teacher", "sim", "--quiet", "--variant", variant, "--seed", "0",
                                              "--torch-threads", "1", "--minutes", str(minutes)]).to_dict()
    frames, updates, simulated = totals["step calls"], totals["update calls"], 60.0 * minutes
    return (f"{task}: {frames / simulated:.0f} frames/s, {updates / frames:.2f} updates a frame "
            f"({updates / simulated:.1f} a simulated s), {1e3 * totals['update'] / updates:.2f} ms CPU an update; "
            f"a frame's CPU: learner {1e3 * totals['learn'] / frames:.1f} ms, act {1e3 * totals['act'] / frames:.2f} ms, "
            f"step {1e3 * totals['step'] / frames:.1f} ms; x{simulated / totals['step']:.2f} on CPU time, "
            f"x{summary['realtime_factor']:.2f} wall; load average {os.getloadavg()[0]:.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.duckie_speed", description=__doc__,
                                     formatter_class=CompactRawDescriptionHelpFormatter)
    parser.add_argument("--minutes", type=number_above(0), default=1.0, metavar="X",
                        help="simulated minutes of the session (default: %(default)s)")
    parser.add_argument("--variant", default="A", help="the session's variant (default: %(default)s)")
    parser.add_argument("--learner-cost", nargs="+", metavar="TASK", choices=TASKS,
                        help="instead: these tasks' learner cost in CPU time")
    args = parser.parse_args()
    torch.set_num_threads(1)
    if args.learner_cost:
        for task in args.learner_cost:
            print(learner_cost(task, args.minutes, args.variant), flush=True)
        return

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
