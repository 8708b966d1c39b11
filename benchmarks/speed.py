"""Speed benchmark: the environment step and its parts, the learner's steps, and a whole session.

    python -m benchmarks.speed [--minutes 10] [--variant A]

Targets: an environment step (IK, physics, render) under 1.5 ms; a real-time factor of at
least 20 for variant A at 10 Hz (30 is the aim).
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import os
import time
from collections.abc import Iterator

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import torch  # noqa: E402

from dcoach.session.cli_config import CompactRawDescriptionHelpFormatter, number_above  # noqa: E402


def timed(fn, repeats: int) -> np.ndarray:
    """Wall times [ms] of `repeats` calls of fn, after 20 warm-up calls."""
    for _ in range(20):
        fn()
    times = np.empty(repeats)
    for index in range(repeats):
        start = time.perf_counter()
        fn()
        times[index] = time.perf_counter() - start
    return 1e3 * times


def report(name: str, times_ms: np.ndarray) -> None:
    print(f"  {name:<42} mean {times_ms.mean():6.3f} ms   p50 {np.percentile(times_ms, 50):6.3f}"
          f"   p99 {np.percentile(times_ms, 99):6.3f}")


@contextlib.contextmanager
def time_session_parts(parts: dict[str, tuple[type, str]]) -> Iterator[dict[str, float]]:
    """Within the block, total the wall time [s] of each method `parts[label] = (class, name)`
    spent inside `TeachingSession.step` (so the reference runs after a session do not count);
    the yielded dict maps labels to totals, and 'steps' to the session steps taken."""
    from dcoach.session.loop import TeachingSession
    totals = {label: 0.0 for label in parts} | {"steps": 0}
    inside = [False]
    originals = {label: getattr(cls, name) for label, (cls, name) in parts.items()}

    def timing(label: str, method):
        @functools.wraps(method)
        def wrapper(*args, **kwargs):
            if not inside[0]:
                return method(*args, **kwargs)
            start = time.perf_counter()
            try:
                return method(*args, **kwargs)
            finally:
                totals[label] += time.perf_counter() - start
        return wrapper

    session_step = TeachingSession.step

    def counted_step(self):
        inside[0] = True
        try:
            return session_step(self)
        finally:
            inside[0] = False
            totals["steps"] += 1

    for label, (cls, name) in parts.items():
        setattr(cls, name, timing(label, originals[label]))
    TeachingSession.step = counted_step
    try:
        yield totals
    finally:
        TeachingSession.step = session_step
        for label, (cls, name) in parts.items():
            setattr(cls, name, originals[label])


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.speed", description=__doc__,
                                     formatter_class=CompactRawDescriptionHelpFormatter)
    parser.add_argument("--minutes", type=number_above(0), default=10.0, metavar="X",
                        help="simulated minutes of the whole session (default: %(default)s)")
    parser.add_argument("--variant", default="A", help="the whole session's variant (default: %(default)s)")
    args = parser.parse_args()
    torch.set_num_threads(1)

    from dcoach import AgentConfig, DCoachAgent
    from dcoach.arm.suite.reaching import make_env
    from dcoach.session.settings import UserLayer
    from tasks.session_request import SessionRequest
    from tasks.teach import teach_request

    env = make_env()
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = iter(np.clip(np.cumsum(rng.normal(0, 0.1, (100000, 2)), axis=0) % 2 - 1, -1, 1).astype(np.float32))

    def env_step() -> None:
        _, _, _, truncated, _ = env.step(next(actions))
        if truncated:
            env.reset(seed=1)

    print("environment (reacher, 64x64 observation):")
    report("env.step (IK + physics + render + cost)", timed(env_step, 3000))
    target = env.scene.world_to_arm(env.workspace.action_to_point(np.array([0.3, -0.2])))
    report("  mink IK (3 iterations)", timed(lambda: env.ik.solve(target, 0.1), 2000))
    timestep = env.scene.model.opt.timestep
    report(f"  physics ({round(0.1 / timestep)} steps of {1e3 * timestep:g} ms)",
           timed(lambda: env.backend.advance(0.1), 2000))
    report("  render 128x128 + area average to 64x64", timed(lambda: env.backend.observation(64, 64), 2000))
    report("  full frame 640x480 (viewing only)", timed(env.backend.full_frame, 200))

    print("learner (64x64x3, batch 8, 1 thread):")
    agent = DCoachAgent((64, 64, 3), 2, AgentConfig(), seed=0)
    observation = env.reset(seed=0)[0]
    for _ in range(30):
        agent.buffer.append(observation, np.zeros(2, np.float32))
    labels = np.zeros((1, 2), np.float32)
    report("act", timed(lambda: agent.act(observation), 2000))
    for frozen in (False, True):
        agent.encoder_frozen = frozen
        state = "frozen" if frozen else "unfrozen"
        report(f"correction step (1 image), encoder {state}",
               timed(lambda: agent._update(observation[None], labels, with_autoencoder=False), 500))
        report(f"batch update (AE measured), encoder {state}",
               timed(agent._batch_update, 500))
    env.close()

    print(f"session (variant {args.variant}, 10 Hz, {args.minutes:g} simulated minutes, the default PyTorch threads):")
    from dcoach.arm.env import ArmEnv
    from dcoach.teachers import SimulatedTeacher
    parts = {"agent.learn": (DCoachAgent, "learn"), "env.step": (ArmEnv, "step"), "agent.act": (DCoachAgent, "act"),
             "teacher.feedback": (SimulatedTeacher, "feedback")}
    with time_session_parts(parts) as totals:
        summary = teach_request("reacher", SessionRequest(UserLayer({
            "SessionConfig.quiet": True, "AgentConfig.variant": args.variant,
            "SessionConfig.minutes": args.minutes}))).to_dict()
    steps = max(1, totals["steps"])
    for label in parts:
        print(f"  {label:<18} {1e3 * totals[label] / steps:6.3f} ms a session step")
    learner_ms = 1e3 * (totals["agent.learn"] + totals["agent.act"]) / steps
    print(f"  the learner alone (act + learn) allows at most x{100.0 / learner_ms:.1f} at 10 Hz")
    print(f"  full step with learning: p50 {summary['step_ms_p50']:.2f} ms, p99 {summary['step_ms_p99']:.2f} ms")
    print(f"  realtime factor x{summary['realtime_factor']:.1f} (target >= 20, aim 30); "
          f"encoder frozen at the end: {summary['encoder_frozen']}")


if __name__ == "__main__":
    main()
