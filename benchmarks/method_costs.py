"""What one batch update costs for each method on the image policy, and what CLIC's implicit form
(an energy model whose counterexamples and actions come from Langevin sampling) would cost.

    python -m benchmarks.method_costs [--repeats 200] [--threads 1]

A batch update: N = 8 images of 64x64x3 from a buffer of 40 corrections, 2 action dimensions,
the tuned settings (A with its autoencoder step, never frozen here). The implicit form is a
prototype over the same encoder: an energy head E(latent, a) (two 300-unit ReLU layers), trained
with 512 counterexamples per sample drawn by 25 Langevin steps (the CLIC repository's
`make_counter_example_actions`), and an action drawn from 512 samples by 50 Langevin steps.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
import torch
from torch import nn

from benchmarks.speed import report, timed
from dcoach.agent import AgentConfig
from dcoach.learners import make_agent
from dcoach.networks import DCoachNetwork, images_to_tensor
from dcoach.session.cli_config import integer_in

IMAGES = gym.spaces.Box(0, 255, (64, 64, 3), np.uint8)
ACTIONS = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
METHODS = ("C", "A", "bd-coach", "clic")


def batch_update_ms(variant: str, repeats: int, rng: np.random.Generator) -> np.ndarray:
    """Wall times [ms] of `repeats` batch updates of `variant` with 40 corrections in its buffer."""
    agent = make_agent(IMAGES, ACTIONS, AgentConfig(variant=variant, ae_threshold=0.0), seed=0)
    for _ in range(40):
        image = rng.integers(0, 255, IMAGES.shape, dtype=np.uint8)
        agent.learn(image, agent.act(image), np.array([1, -1], np.int8))
    return timed(agent._batch_update, repeats)


class ImplicitPrototype:
    """An energy model over the D-COACH encoder, timed for one update and one action."""

    SAMPLES = 512

    def __init__(self, rng: np.random.Generator):
        self.network = DCoachNetwork(IMAGES.shape, ACTIONS.shape[0])
        latent = self.network.latent_size
        self.energy = nn.Sequential(nn.Linear(latent + 2, 300), nn.ReLU(), nn.Linear(300, 300), nn.ReLU(),
                                    nn.Linear(300, 1))
        parameters = list(self.network.encoder.parameters()) + list(self.energy.parameters())
        self.optimizer = torch.optim.Adam(parameters, lr=1e-3)
        self.images = images_to_tensor(rng.integers(0, 255, (8, *IMAGES.shape), dtype=np.uint8))

    def langevin(self, latent: torch.Tensor, iterations: int) -> torch.Tensor:
        """SAMPLES actions (B, SAMPLES, 2) per latent (B, D), moved down the energy `iterations` times."""
        batch = latent.shape[0]
        tiled = latent.detach().repeat_interleave(self.SAMPLES, 0)
        actions = torch.rand(batch * self.SAMPLES, 2) * 2 - 1
        for _ in range(iterations):
            actions.requires_grad_(True)
            gradient, = torch.autograd.grad(self.energy(torch.cat([tiled, actions], 1)).sum(), actions)
            actions = (actions - 0.01 * gradient + 0.01 * torch.randn_like(actions)).clamp(-1, 1).detach()
        return actions.view(batch, self.SAMPLES, 2)

    def update(self) -> None:
        """InfoNCE on one positive and SAMPLES Langevin counterexamples per image (B = 8)."""
        latent = self.network.encoder(self.images).flatten(1)
        actions = torch.cat([torch.rand(8, 1, 2), self.langevin(latent, 25)], 1)
        pairs = torch.cat([latent[:, None, :].expand(-1, self.SAMPLES + 1, -1), actions], 2)
        loss = nn.functional.cross_entropy(-self.energy(pairs).squeeze(2), torch.zeros(8, dtype=torch.long))
        self.optimizer.zero_grad()
        loss.backward()
        self.optimizer.step()

    def act(self) -> None:
        with torch.no_grad():
            latent = self.network.encoder(self.images[:1]).flatten(1)
        self.langevin(latent, 50)


def seconds_of(step) -> float:
    start = time.perf_counter()
    step()
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.method_costs", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=integer_in(1), default=200,
                        help="timed batch updates per method (default: 200)")
    parser.add_argument("--threads", type=integer_in(1), default=1, help="torch threads (default: 1)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(0)
    print(f"one batch update (N = 8, 64x64x3, {args.threads} thread(s)):")
    for variant in METHODS:
        report(variant, batch_update_ms(variant, args.repeats, rng))
    prototype = ImplicitPrototype(rng)
    repeats = max(3, args.repeats // 20)
    for name, step in (("implicit CLIC update (512 x 25 Langevin)", prototype.update),
                       ("implicit CLIC action (512 x 50 Langevin)", prototype.act)):
        step()  # one warm-up: each takes seconds
        report(name, np.array([seconds_of(step) for _ in range(repeats)]) * 1e3)


if __name__ == "__main__":
    main()
