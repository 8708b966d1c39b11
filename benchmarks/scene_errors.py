"""How much a trained autoencoder's reconstruction error depends on the cluttered scene it sees.

    python -m benchmarks.scene_errors POLICY.pt [POLICY.pt ...] [--scenes 40] [--steps 20]

For each policy (a session's policy.pt, trained with the autoencoder: A or B, on an arm task), `--scenes`
new cluttered episodes of its task (the held-out episodes' seeds, which no teaching session uses), each
`--steps` steps of small random actions from its reset (fewer where the episode ends): the mean
squared reconstruction error over each episode's frames, as the freezing decision measures it (the
network's input against its reconstruction). Prints the median, the 10-90% range and the extremes
over the scenes, and the median by the workspace's look (plain, checkered, grained). A fixed epsilon
freezes A in the scenes below it and unfreezes it in the others, so this spread says how much of A's
time frozen the scenes decide.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import torch  # noqa: E402

from dcoach.arm.clutter import WORKSPACE_GEOM  # noqa: E402
from dcoach.checkpoint import load_policy  # noqa: E402
from dcoach.errors import ConfigError, DCoachError  # noqa: E402
from dcoach.networks import DCoachNetwork, observations_to_tensor  # noqa: E402
from dcoach.session.cli_config import CompactHelpFormatter, integer_in  # noqa: E402
from dcoach.session.record import episode_seed  # noqa: E402
from dcoach.session.held_out import HELD_OUT_SEED  # noqa: E402
from dcoach.registry.task_specs import task_spec  # noqa: E402
from dcoach.variants import is_variant, variant_spec  # noqa: E402

ACTION_SCALE = 0.3
"""The random actions' share of the action range: the arm moves about, as in a session."""


def scene_errors(policy: Path, scenes: int, steps: int) -> tuple[np.ndarray, list[str]]:
    """(each scene's mean reconstruction error (scenes,), each scene's workspace look)."""
    network, metadata = load_policy(policy)
    spec = task_spec(metadata["task"])
    if "scene" not in {option.name for option in dataclasses.fields(spec.env_config)}:
        raise ConfigError(f"{policy} holds a policy for task {spec.name!r}, which has no cluttered scene; "
                          "scene errors need a policy of a task that has one (reacher or pusher)")
    variant = metadata.get("variant")  # None: a policy saved by hand
    taught_with_autoencoder = variant is None or (is_variant(variant) and variant_spec(variant).uses_autoencoder)
    if not isinstance(network, DCoachNetwork) or network.decoder is None or not taught_with_autoencoder:
        raise ConfigError(f"{policy} holds a {metadata.get('variant') or metadata['kind']} policy; scene errors need "
                          "an image policy taught with its autoencoder (variant A or B)")
    env = spec.make_env(config=spec.env_config(scene="cluttered"))
    model = env.unwrapped.scene.model
    look_of = {material: look for look, material in env.unwrapped.clutter.materials[WORKSPACE_GEOM].items()}
    rng = np.random.default_rng(0)
    errors, looks = [], []
    for scene in range(scenes):
        observation, _ = env.reset(seed=episode_seed(HELD_OUT_SEED, scene))
        frames = [observation]
        for _ in range(steps):
            action = rng.uniform(-ACTION_SCALE, ACTION_SCALE, env.action_space.shape).astype(np.float32)
            observation, _, terminated, truncated, _ = env.step(action)
            frames.append(observation)
            if terminated or truncated:
                break
        images = observations_to_tensor(np.stack(frames))
        with torch.no_grad():
            errors.append(float(torch.nn.functional.mse_loss(network.reconstruct(images), images)))
        looks.append(look_of[int(model.geom_matid[model.geom(WORKSPACE_GEOM).id])])
    env.close()
    return np.array(errors), looks


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.scene_errors", description=__doc__.split("\n\n")[0],
                                     formatter_class=CompactHelpFormatter)
    parser.add_argument("policies", nargs="+", type=Path, metavar="POLICY.pt",
                        help="a session's policy.pt trained with the autoencoder (A or B)")
    parser.add_argument("--scenes", type=integer_in(1), default=40, metavar="N",
                        help="new cluttered episodes a policy (default: %(default)s)")
    parser.add_argument("--steps", type=integer_in(1), default=20, metavar="N",
                        help="steps of each episode (default: %(default)s)")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    for policy in args.policies:
        try:
            errors, looks = scene_errors(policy, args.scenes, args.steps)
        except DCoachError as error:
            parser.error(str(error))
        low, high = np.percentile(errors, [10, 90])
        by_look = {look: float(np.median([e for e, kind in zip(errors, looks) if kind == look]))
                   for look in sorted(set(looks))}
        print(f"{policy}: median {np.median(errors):.4f}, 10-90% {low:.4f}-{high:.4f}, "
              f"min {errors.min():.4f}, max {errors.max():.4f}; by the workspace's look: "
              + ", ".join(f"{look} {value:.4f}" for look, value in by_look.items()))


if __name__ == "__main__":
    main()
