"""Whether Duckie Racing's figures tell a good lane-follower from a bad one: the paper's return
R = 100 v theta - |d| beside the lane-keeping figures (the share of frames in the right lane, the
mean |d|), for the expert and for drivers that stand, drive straight, weave or keep the wrong
lane, over the same seeded episodes.

    python -m benchmarks.duckie_metric [--episodes 10] [--noise 1 3]
    python -m benchmarks.duckie_metric --policy POLICY.pt [POLICY.pt ...] [--episodes 3]

Drives on the state alone (no camera is rendered). Weaving: the expert's action with Gaussian
noise of standard deviation `--noise` added to its angular command each frame (seeded per
episode). Wrong lane: the hand-tuned controller on the left lane's centre line. `--policy`: the
expert and each image policy given (a duckie session's policy.pt) driving alone from the camera.
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from benchmarks.duckie_expert import expert, standing
from dcoach.duckie import DuckieConfig, DuckieRacingEnv, LaneControllerGains
from dcoach.duckie.track import LANE_OFFSET, wrap
from dcoach.session.cli_config import CompactRawDescriptionHelpFormatter, integer_in, number_above

Driver = Callable[[DuckieRacingEnv, dict, np.random.Generator], np.ndarray]
"""driver(env, info, rng) -> action (2,): one frame's action on the state."""


@dataclass(frozen=True)
class EpisodeFigures:
    """One episode's figures."""

    score: float
    """The paper's return (the sum of R)."""
    frames: int
    """Frames driven (fewer than the episode's when it ended off the road)."""
    in_lane: float
    """Share of the frames with the robot in the right lane (info['in_lane'])."""
    mean_distance: float
    """Mean |d| [m] over the frames."""
    travelled: float
    """Distance along gamma [m] (the sum of v theta / 30 s)."""


def drive_episode(env: DuckieRacingEnv, seed: int, driver: Driver) -> EpisodeFigures:
    """The figures of one seeded episode driven by `driver`."""
    rng = np.random.default_rng(seed)
    _, info = env.reset(seed=seed)
    total, frames, lane, distance, travelled, done = 0.0, 0, 0, 0.0, 0.0, False
    while not done:
        _, reward, terminated, truncated, info = env.step(driver(env, info, rng))
        total, frames, done = total + reward, frames + 1, terminated or truncated
        lane, distance = lane + info["in_lane"], distance + abs(info["d"])
        travelled += info["v"] * info["theta"] * env.control_period
    return EpisodeFigures(total, frames, lane / frames, distance / frames, travelled)


def thousands(value: float) -> str:
    """value with one decimal and its thousands set apart by spaces, as the docs' tables."""
    return f"{value:,.1f}".replace(",", " ")


def weaving(noise: float) -> Driver:
    """The expert with N(0, noise) added to its angular command."""
    def drive(env: DuckieRacingEnv, info: dict, rng: np.random.Generator) -> np.ndarray:
        return info["teacher_action"] + np.array([0.0, rng.normal(0.0, noise)], dtype=np.float32)
    return drive


def left_lane(gains: LaneControllerGains = LaneControllerGains(1.0, 20.0, 4.0)) -> Driver:
    """The hand-tuned controller (the best of benchmarks.duckie_expert's grid) on the left lane's
    centre line, 2 LANE_OFFSET left of gamma."""
    def drive(env: DuckieRacingEnv, info: dict, rng: np.random.Generator) -> np.ndarray:
        x, y, yaw = env.robot_pose()
        _, heading = env.curve.frame(info["s"])
        angular = -gains.distance_gain * (info["d"] - 2 * LANE_OFFSET) - gains.heading_gain * wrap(yaw - heading)
        return np.clip(np.array([gains.speed, angular]), -1.0, 1.0).astype(np.float32)
    return drive


def image_policy(path: Path) -> Driver:
    """The image policy in `path` (a duckie session's policy.pt) acting on the observation."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    import torch

    from dcoach.checkpoint import load_policy
    torch.set_num_threads(1)
    network, _ = load_policy(path, task="duckie")

    def drive(env: DuckieRacingEnv, info: dict, rng: np.random.Generator) -> np.ndarray:
        return network.act(env.observation())
    return drive


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.duckie_metric", description=__doc__,
                                     formatter_class=CompactRawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=integer_in(1), default=10, metavar="N",
                        help="episodes, seeds 0..N-1 (default: 10)")
    parser.add_argument("--noise", type=number_above(0), nargs="+", default=[1.0, 3.0], metavar="SD",
                        help="the weaving drivers' angular noise (default: 1 3)")
    parser.add_argument("--policy", nargs="+", type=Path, metavar="POLICY.pt",
                        help="instead: the expert and these image policies, from the camera")
    args = parser.parse_args(argv)
    env = DuckieRacingEnv(DuckieConfig(), camera=bool(args.policy))
    the_expert: tuple[str, Driver] = ("the expert", lambda env, info, rng: expert(env, info))
    drivers: list[tuple[str, Driver]] = [the_expert, *[(str(path), image_policy(path)) for path in args.policy]] \
        if args.policy else [
        the_expert,
        ("the expert at half speed", lambda env, info, rng: info["teacher_action"] * np.array([0.5, 0.5], np.float32)),
        *[(f"weaving (expert, angular noise sd {noise:g})", weaving(noise)) for noise in args.noise],
        ("the left lane at full speed", left_lane()),
        ("straight at full speed", lambda env, info, rng: np.array([1.0, 0.0], np.float32)),
        ("standing still", lambda env, info, rng: standing(env, info)),
    ]
    print("| driver | mean return | min | max | off the road | in the lane | mean abs(d) [cm] | along gamma [m] |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, driver in drivers:
        runs = [drive_episode(env, seed, driver) for seed in range(args.episodes)]
        scores = [run.score for run in runs]
        off = sum(run.frames < env.config.episode_steps for run in runs)
        print(f"| {name} | {thousands(np.mean(scores))} | {thousands(min(scores))} | {thousands(max(scores))} | {off} | "
              f"{np.mean([run.in_lane for run in runs]):.3f} | {100 * np.mean([run.mean_distance for run in runs]):.1f} | "
              f"{np.mean([run.travelled for run in runs]):.2f} |", flush=True)
    env.close()


if __name__ == "__main__":
    main()
