"""The reconstruction error a Duckie Racing session's autoencoder has settled at, on new frames:
what the task's epsilon must lie above for variant A to freeze its encoder.

    python -m benchmarks.duckie_errors POLICY.pt [POLICY.pt ...] [--episodes 5] [--frames 300]

For each policy (a duckie session's policy.pt taught with the autoencoder, A or B), `--episodes` new
episodes (the held-out episodes' seeds, which no teaching session uses) driven by the expert for
`--frames` frames each: the mean squared reconstruction error of batches of 8 consecutive frames, as
a batch update measures it (MSE per pixel in [0, 1] units). Prints the median and the 10-90% range
over the batches, and the mean of the episodes' means.
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Iterator
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import torch  # noqa: E402

from dcoach.checkpoint import load_policy  # noqa: E402
from dcoach.duckie import make_env  # noqa: E402
from dcoach.errors import ConfigError, DCoachError  # noqa: E402
from dcoach.networks import DCoachNetwork, observations_to_tensor  # noqa: E402
from dcoach.session.cli_config import CompactHelpFormatter, integer_in  # noqa: E402
from dcoach.session.held_out import HELD_OUT_SEED  # noqa: E402
from dcoach.session.record import episode_seed  # noqa: E402

BATCH = 8
"""Frames a measured batch (the task's N)."""


def image_policy(policy: Path, needs: str = "an image policy taught with its autoencoder (variant A or B)",
                 ) -> DCoachNetwork:
    """The duckie image policy in `policy` (one with an encoder and a decoder); ConfigError for a state
    or COACH policy, saying that the measurement `needs` what."""
    network, metadata = load_policy(policy, task="duckie")
    if not isinstance(network, DCoachNetwork) or not network.has_autoencoder:
        raise ConfigError(f"{policy} holds a {metadata.get('variant') or metadata['kind']} policy; this needs {needs}")
    return network


def expert_episodes(episodes: int, frames: int) -> Iterator[np.ndarray]:
    """The camera's frames (T, H, W, C) uint8, T <= `frames`, of `episodes` new episodes (the held-out
    episodes' seeds, which no teaching session uses) driven by the expert."""
    env = make_env()
    try:
        for episode in range(episodes):
            observation, info = env.reset(seed=episode_seed(HELD_OUT_SEED, episode))
            images = [observation]
            for _ in range(frames - 1):
                observation, _, terminated, truncated, info = env.step(info["teacher_action"])
                images.append(observation)
                if terminated or truncated:
                    break
            yield np.stack(images)
    finally:
        env.close()


def batch_errors(policy: Path, episodes: int, frames: int) -> np.ndarray:
    """Each batch's mean reconstruction error (batches,) over the episodes' expert-driven frames."""
    network = image_policy(policy)
    errors = []
    for images in expert_episodes(episodes, frames):
        for start in range(0, len(images) - BATCH + 1, BATCH):
            x = observations_to_tensor(images[start:start + BATCH])
            with torch.no_grad():
                errors.append(float(torch.nn.functional.mse_loss(network.reconstruct(x), x)))
    return np.array(errors)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.duckie_errors", description=__doc__.split("\n\n")[0],
                                     formatter_class=CompactHelpFormatter)
    parser.add_argument("policies", nargs="+", type=Path, metavar="POLICY.pt",
                        help="a duckie session's policy.pt taught with the autoencoder (A or B)")
    parser.add_argument("--episodes", type=integer_in(1), default=5, metavar="N",
                        help="new episodes a policy (default: %(default)s)")
    parser.add_argument("--frames", type=integer_in(1), default=300, metavar="N",
                        help="frames an episode (default: %(default)s)")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    for policy in args.policies:
        try:
            errors = batch_errors(policy, args.episodes, args.frames)
        except DCoachError as error:
            parser.error(str(error))
        low, high = np.percentile(errors, [10, 90])
        print(f"{policy}: {errors.size} batches, median {np.median(errors):.4f}, 10-90% {low:.4f}-{high:.4f}, "
              f"mean {errors.mean():.4f}, max {errors.max():.4f}")


if __name__ == "__main__":
    main()
