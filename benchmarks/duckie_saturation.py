"""How far a Duckie Racing image policy's tanh head is driven into saturation on new frames: a
policy whose units sit at +-1 has stopped answering its image (it steers the same way whatever
it sees) and a correction's gradient through them is nearly zero.

    python -m benchmarks.duckie_saturation POLICY.pt [POLICY.pt ...] [--episodes 3] [--frames 300]

For each policy (a duckie session's policy.pt, any image variant), `--episodes` new episodes (the
held-out episodes' seeds, which no teaching session uses) driven by the expert for `--frames`
frames each, fed through the policy. Prints, over all the frames: the latent's largest and mean
absolute value; each hidden layer's share of unit outputs beyond |t| > 0.99; and each action
dimension's mean and standard deviation (near 0: the policy ignores its input there), with its
output unit's mean absolute pre-activation and share beyond 0.99. The expert's throttle is always
full, so a saturated throttle is the lane's answer; a saturated steering is not.
"""

from __future__ import annotations

import argparse
import os
from dataclasses import dataclass
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import torch  # noqa: E402

from benchmarks.duckie_errors import expert_episodes, image_policy  # noqa: E402
from dcoach.errors import DCoachError  # noqa: E402
from dcoach.networks import DCoachNetwork, observations_to_tensor  # noqa: E402
from dcoach.session.cli_config import CompactHelpFormatter, integer_in  # noqa: E402

SATURATED = 0.99
"""|tanh| beyond which a unit counts as saturated (its derivative below 0.02)."""


@dataclass(frozen=True)
class Saturation:
    """One policy's head over a set of frames."""

    frames: int
    latent_max: float
    """Largest |z| of the encoder's latent (what the head reads)."""
    latent_mean: float
    """Mean |z|."""
    hidden_saturated: tuple[float, ...]
    """Each hidden layer's share of unit outputs with |t| > SATURATED, in [0, 1]."""
    output_preactivation: tuple[float, ...]
    """Each action dimension's mean |pre-activation| (tanh's argument) at the output layer."""
    output_saturated: tuple[float, ...]
    """Each action dimension's share of outputs with |t| > SATURATED."""
    action_mean: tuple[float, ...]
    """Each action dimension's mean (in the action's bounds)."""
    action_std: tuple[float, ...]
    """Each action dimension's standard deviation over the frames."""


def saturation(network: DCoachNetwork, frames: list[np.ndarray]) -> Saturation:
    """The head of `network` over `frames` (each (T, H, W, C) uint8)."""
    # PolicyHead is Linear, Tanh pairs: each Linear's output is a layer's pre-activation.
    linear_layers = [layer for layer in network.head.layers if isinstance(layer, torch.nn.Linear)]
    latents: list[torch.Tensor] = []
    preactivations: list[list[torch.Tensor]] = [[] for _ in linear_layers]
    with torch.no_grad():
        for images in frames:
            latent = network.encoder(observations_to_tensor(images))
            latents.append(latent.flatten(1))
            t = network.readout(latent)
            for layer, linear in enumerate(linear_layers):
                preactivations[layer].append(linear(t))
                t = torch.tanh(preactivations[layer][-1])
    latent = torch.cat(latents).abs()
    *hidden, output = (torch.tanh(torch.cat(layer)) for layer in preactivations)
    action = network.to_bounds(output)
    return Saturation(
        frames=int(latent.shape[0]), latent_max=float(latent.max()), latent_mean=float(latent.mean()),
        hidden_saturated=tuple(float((h.abs() > SATURATED).float().mean()) for h in hidden),
        output_preactivation=tuple(torch.cat(preactivations[-1]).abs().mean(0).tolist()),
        output_saturated=tuple((output.abs() > SATURATED).float().mean(0).tolist()),
        action_mean=tuple(action.mean(0).tolist()), action_std=tuple(action.std(0).tolist()))


def describe(figures: Saturation) -> str:
    """One line of `figures`."""
    hidden = ", ".join(f"{share:.0%}" for share in figures.hidden_saturated)
    actions = ", ".join(f"{mean:+.2f} sd {std:.2f} (pre-activation {pre:.1f}, {share:.0%} beyond)"
                        for mean, std, pre, share in zip(figures.action_mean, figures.action_std,
                                                         figures.output_preactivation, figures.output_saturated))
    return (f"{figures.frames} frames: latent max {figures.latent_max:.2f}, mean {figures.latent_mean:.3f}; "
            f"hidden units beyond {SATURATED}: {hidden}; actions {actions}")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.duckie_saturation",
                                     description=__doc__.split("\n\n")[0], formatter_class=CompactHelpFormatter)
    parser.add_argument("policies", nargs="+", type=Path, metavar="POLICY.pt",
                        help="a duckie session's policy.pt (variant A, B or C)")
    parser.add_argument("--episodes", type=integer_in(1), default=3, metavar="N",
                        help="new episodes (default: %(default)s)")
    parser.add_argument("--frames", type=integer_in(1), default=300, metavar="N",
                        help="frames an episode (default: %(default)s)")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    try:
        networks = [image_policy(policy, "an image policy (variant A, B or C)") for policy in args.policies]
    except DCoachError as error:
        parser.error(str(error))
    frames = list(expert_episodes(args.episodes, args.frames))
    for policy, network in zip(args.policies, networks):
        print(f"{policy}: {describe(saturation(network, frames))}")


if __name__ == "__main__":
    main()
