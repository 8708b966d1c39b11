"""The Car Racing expert's return over seeded tracks: the simulated teacher's level.

    python -m benchmarks.car_expert [--tracks 20] [--seed 0] [--lookahead 6 ...]
    python -m benchmarks.car_expert --policy [PATH]

Prints each track's return, tiles visited and frames, then the mean (the target: >= 800, the
environment counts as solved at 900). The expert's options are the task's (`--help`). With
`--policy` an image policy's checkpoint drives instead, on the 64x64 grey view a session's policy
sees (no PATH: the one the package ships for `--teacher policy`; its target: >= 700).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from dcoach.car import CarRacingConfig, ExpertConfig, make_env
from dcoach.errors import DCoachError
from dcoach.policy_teacher import PolicyOracle, load_teacher_policy
from dcoach.registry.task_specs import SHIPPED_CAR_TEACHER
from dcoach.session.cli_config import (CompactRawDescriptionHelpFormatter, add_config_options, config_from_args,
                                       integer_in)


def run_track(env, seed: int) -> tuple[float, int, int, int]:
    """The expert (info['teacher_action']) driving track `seed` to its end: (return, tiles visited,
    tiles, frames)."""
    _, info = env.reset(seed=seed)
    total, frames, done = 0.0, 0, False
    while not done:
        _, reward, terminated, truncated, info = env.step(info["teacher_action"])
        total, frames, done = total + reward, frames + 1, terminated or truncated
    return total, info["tiles"], info["track_tiles"], frames


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.car_expert", description=__doc__,
                                     formatter_class=CompactRawDescriptionHelpFormatter)
    parser.add_argument("--tracks", type=integer_in(1), default=20, metavar="N",
                        help="tracks to drive (default: %(default)s)")
    parser.add_argument("--seed", type=integer_in(0), default=0, metavar="S",
                        help="track i is reset with seed S + i (default: %(default)s)")
    parser.add_argument("--policy", type=Path, nargs="?", const=SHIPPED_CAR_TEACHER, default=None, metavar="PATH",
                        help="drive with this policy instead of the expert (no PATH: the shipped one)")
    add_config_options(parser, ExpertConfig, "expert")
    args = parser.parse_args(argv)
    env = make_env(CarRacingConfig(), config_from_args(ExpertConfig, args))
    if args.policy is not None:
        try:
            env = PolicyOracle(env, load_teacher_policy(args.policy, "car_racing"))
        except DCoachError as error:
            parser.error(str(error))
        print(f"driving with the policy {args.policy}")
    returns, start = [], time.perf_counter()
    for seed in range(args.seed, args.seed + args.tracks):
        total, tiles, track_tiles, frames = run_track(env, seed)
        returns.append(total)
        print(f"track {seed:3d}: return {total:7.1f}  tiles {tiles:3d}/{track_tiles:3d}  frames {frames:4d}", flush=True)
    env.close()
    print(f"mean return {np.mean(returns):.1f} over {len(returns)} tracks (min {np.min(returns):.1f}, "
          f"max {np.max(returns):.1f}); {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
