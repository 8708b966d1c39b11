"""The Duckie Racing expert's return over seeded episodes, beside standing still and the best
hand-tuned lane controller: the simulated teacher's level.

    python -m benchmarks.duckie_expert [--episodes 20] [--search-episodes 3] [--lookahead 0.12 ...]
    python -m benchmarks.duckie_expert --policy [PATH]

Drives on the state alone (no camera is rendered). The hand-tuned controller (gym-duckietown's
basic_control: angular = -kd d - kh heading error, at a fixed speed) is searched over a grid of
speeds and gains on the first `--search-episodes` episodes, and its best is then driven on all of
them. The target: the expert at least 0.9 of the best hand-tuned return.

With `--policy`, an image policy's checkpoint drives too, on the 64x64 grey view a session's
policy sees (no PATH: the one the package ships for `--teacher policy`), beside the expert on the
same episodes, with the share of steps each spends in the right lane (the return alone does not
reward lane keeping: docs/duckie.md).
"""

from __future__ import annotations

import argparse
import itertools
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from dcoach.errors import DCoachError
from dcoach.policy_teacher import PolicyOracle, load_teacher_policy
from dcoach.registry.task_specs import SHIPPED_DUCKIE_TEACHER
from dcoach.duckie import DuckieConfig, DuckieExpertConfig, DuckieRacingEnv, LaneControllerGains, lane_controller_action
from dcoach.session.cli_config import (CompactRawDescriptionHelpFormatter, add_config_options, config_from_args,
                                       integer_in)

SPEEDS = (0.8, 1.0)
DISTANCE_GAINS = (5.0, 10.0, 20.0)
HEADING_GAINS = (1.0, 2.0, 4.0)
"""The hand-tuned controller's grid."""


def episode_return(env: DuckieRacingEnv, seed: int, driver: Callable[[DuckieRacingEnv, dict], np.ndarray]
                   ) -> tuple[float, int, float]:
    """(return, frames, share of frames in the right lane) of one seeded episode driven by
    driver(env, info) -> action."""
    _, info = env.reset(seed=seed)
    total, frames, in_lane, done = 0.0, 0, 0, False
    while not done:
        _, reward, terminated, truncated, info = env.step(driver(env, info))
        total, frames, in_lane, done = total + reward, frames + 1, in_lane + info["in_lane"], terminated or truncated
    return total, frames, in_lane / frames


def mean_return(env: DuckieRacingEnv, seeds: range, driver) -> tuple[float, list[float], list[int], float]:
    """(mean return, returns, frames, mean in-lane share) over the episodes of `seeds`."""
    runs = [episode_return(env, seed, driver) for seed in seeds]
    returns, frames = [r for r, _, _ in runs], [f for _, f, _ in runs]
    return float(np.mean(returns)), returns, frames, float(np.mean([share for _, _, share in runs]))


def expert(env: DuckieRacingEnv, info: dict) -> np.ndarray:
    return info["teacher_action"]


def standing(env: DuckieRacingEnv, info: dict) -> np.ndarray:
    return env.home_action


def controller(gains: LaneControllerGains):
    def drive(env: DuckieRacingEnv, info: dict) -> np.ndarray:
        return lane_controller_action(gains, env.curve, *env.robot_pose())
    return drive


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.duckie_expert", description=__doc__,
                                     formatter_class=CompactRawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=integer_in(1), default=20, metavar="N",
                        help="episodes, seeds 0..N-1 (default: 20)")
    parser.add_argument("--search-episodes", type=integer_in(1), default=3, metavar="N",
                        help="episodes the controller's grid is searched on (default: %(default)s)")
    parser.add_argument("--policy", type=Path, nargs="?", const=SHIPPED_DUCKIE_TEACHER, default=None, metavar="PATH",
                        help="drive an image policy beside the expert (no PATH: the shipped one)")
    add_config_options(parser, DuckieExpertConfig, "expert")
    args = parser.parse_args(argv)
    expert_config = config_from_args(DuckieExpertConfig, args)
    if args.policy is not None:
        try:
            policy = load_teacher_policy(args.policy, "duckie")
        except DCoachError as error:
            parser.error(str(error))
        compare_policy(args.policy, policy, expert_config, range(args.episodes))
        return
    env = DuckieRacingEnv(DuckieConfig(), expert_config, camera=False)
    seeds, start = range(args.episodes), time.perf_counter()
    best, best_gains = -np.inf, None
    for speed, distance_gain, heading_gain in itertools.product(SPEEDS, DISTANCE_GAINS, HEADING_GAINS):
        gains = LaneControllerGains(speed, distance_gain, heading_gain)
        score, _, frames, _ = mean_return(env, range(args.search_episodes), controller(gains))
        print(f"hand-tuned speed {speed} distance gain {distance_gain:4.1f} heading gain {heading_gain}: "
              f"mean return {score:8.1f} (frames {min(frames)}-{max(frames)})", flush=True)
        if score > best:
            best, best_gains = score, gains
    rows = [("expert (pure pursuit)", expert), (f"best hand-tuned {best_gains}", controller(best_gains)),
            ("standing still", standing)]
    results = {name: report(name, env, seeds, driver) for name, driver in rows}
    hand = results[rows[1][0]]
    print(f"expert / best hand-tuned: {results[rows[0][0]] / hand:.3f}  ({time.perf_counter() - start:.0f} s)")
    env.close()


def report(name: str, env, seeds: range, driver) -> float:
    """Drive the episodes of `seeds`, print one line of figures, return the mean return."""
    score, returns, frames, in_lane = mean_return(env, seeds, driver)
    print(f"{name}: mean return {score:.1f} over {len(seeds)} episodes (min {min(returns):.1f}, max "
          f"{max(returns):.1f}; {sum(f < env.unwrapped.config.episode_steps for f in frames)} ended off the road; "
          f"{100 * in_lane:.1f}% of steps in the right lane)", flush=True)
    return score


def compare_policy(path: Path, policy, expert_config: DuckieExpertConfig, seeds: range) -> None:
    """The image policy at `path` and the expert on the same episodes, and the ratio of their returns."""
    start = time.perf_counter()
    expert_score = report("expert (pure pursuit)", DuckieRacingEnv(DuckieConfig(), expert_config, camera=False),
                          seeds, expert)
    env = PolicyOracle(DuckieRacingEnv(DuckieConfig(), expert_config), policy)  # teacher_action: the policy's
    policy_score = report(f"image policy {path}", env, seeds, expert)
    env.close()
    print(f"image policy / expert: {policy_score / expert_score:.3f}  ({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
