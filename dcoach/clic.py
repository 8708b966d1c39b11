"""CLIC-Explicit: the D-COACH network trained to put its action in the set of actions each
correction marks as desired (Li, Perez-Dattari, Babuska, Della Santina, Kober, arXiv 2502.07645).

The reference is `CLIC_Explicit` of github.com/clic-webpage/CLIC (`src/agents/CLIC_Explicit_tf.py`,
`_policy_single_update_contrastive_sphere`). A relative correction h of action a says: the
desired actions lie beyond a, along e h. With d = e h (e per dimension) and gamma the anchor:

- the half-space: the actions closer to the anchor a + gamma d than to a, that is
  {a' : d . (a' - a) >= gamma |d|^2 / 2}; its cost is the hinge
  max(0, |pi - (a + gamma d)|^2 - |pi - a|^2) = 2 gamma max(0, gamma |d|^2 / 2 - d . (pi - a)),
  the distance to the half-space scaled by 2 gamma |d|;
- the counterexamples c_k = a + gamma d + (1 - gamma) e (cos alpha h + sin alpha |h| u_k), u_k unit
  vectors orthogonal to h: the target a + d turned by alpha about the anchor. The actions closer
  to a + d than to every c_k form a cone about d, of half-angle alpha / 2, with its apex at the
  anchor; its cost is the sum of the hinges max(0, |pi - (a + d)|^2 - |pi - c_k|^2).

Both are zero inside the desired set, so that the policy is pulled into it and not onto one
point; the reference weighs them 0.2 and 0.02 * 128 (per counterexample, averaged). The
implicit forms (CLIC-Circular, CLIC-Half: an energy model sampled by Langevin dynamics) are not
built here: docs/methods.md gives what one of their updates would cost on these machines.
"""

from __future__ import annotations

import math

import torch

from dcoach.correction_learner import CorrectionLearner

HALF_SPACE_WEIGHT = 0.2
"""The reference's weight of the half-space hinge."""
COUNTEREXAMPLE_WEIGHT = 0.02 * 128
"""The reference's weight of the counterexamples' hinges, on their mean (0.02 (128 / K) times
their sum over K)."""
CIRCLE_DIRECTIONS = 8
"""Counterexamples about h for 3 action dimensions (a circle of directions orthogonal to h)."""
SPHERE_DIRECTIONS = 16
"""Counterexamples for more than 3 action dimensions (fixed directions in the orthogonal space)."""


def orthogonal_directions(h: torch.Tensor) -> torch.Tensor:
    """Unit vectors (B, K, A) orthogonal to each nonzero h (B, A): +-1 the one direction for A = 2,
    `CIRCLE_DIRECTIONS` evenly spaced ones for A = 3, `SPHERE_DIRECTIONS` fixed ones beyond; (B, 0, A)
    for A = 1."""
    batch, size = h.shape
    if size == 1:
        return h.new_zeros((batch, 0, 1))
    unit = h / h.norm(dim=1, keepdim=True)
    projector = torch.eye(size) - unit[:, :, None] * unit[:, None, :]
    basis = torch.linalg.eigh(projector).eigenvectors[:, :, 1:]  # (B, A, A - 1): eigenvalue 1, the complement
    if size == 2:
        coefficients = torch.tensor([[1.0], [-1.0]])
    elif size == 3:
        angles = torch.arange(CIRCLE_DIRECTIONS, dtype=torch.float32) * (2 * math.pi / CIRCLE_DIRECTIONS)
        coefficients = torch.stack([torch.cos(angles), torch.sin(angles)], dim=1)
    else:
        generator = torch.Generator().manual_seed(0)
        coefficients = torch.randn((SPHERE_DIRECTIONS, size - 1), generator=generator)
        coefficients = coefficients / coefficients.norm(dim=1, keepdim=True)
    return torch.einsum("kj,baj->bka", coefficients, basis)


def half_space_cost(actions: torch.Tensor, bases: torch.Tensor, h: torch.Tensor, e: torch.Tensor,
                    anchor: float) -> torch.Tensor:
    """max(0, |pi - (a + gamma d)|^2 - |pi - a|^2) (B,) for actions pi (B, A), corrected actions a
    (B, A), corrections h (B, A), e () or (A,), gamma = `anchor`: zero inside the half-space."""
    d = e * h
    return torch.relu(((actions - bases - anchor * d) ** 2).sum(1) - ((actions - bases) ** 2).sum(1))


def cone_cost(actions: torch.Tensor, bases: torch.Tensor, h: torch.Tensor, e: torch.Tensor, anchor: float,
              angle: float) -> torch.Tensor:
    """The mean over the counterexamples of max(0, |pi - (a + d)|^2 - |pi - c_k|^2) (B,) (zero for
    one action dimension, which has none); `angle`: alpha [deg]; as `half_space_cost` otherwise."""
    directions = orthogonal_directions(h)
    if directions.shape[1] == 0:
        return actions.new_zeros(actions.shape[0])
    alpha = math.radians(angle)
    turned = math.cos(alpha) * h[:, None, :] + math.sin(alpha) * h.norm(dim=1)[:, None, None] * directions
    counterexamples = (bases + anchor * e * h)[:, None, :] + (1.0 - anchor) * e * turned  # (B, K, A)
    to_target = ((actions - bases - e * h) ** 2).sum(1)
    to_counterexamples = ((actions[:, None, :] - counterexamples) ** 2).sum(2)
    return torch.relu(to_target[:, None] - to_counterexamples).mean(1)


def desired_set_cost(actions: torch.Tensor, bases: torch.Tensor, h: torch.Tensor, e: torch.Tensor, anchor: float,
                     angle: float) -> torch.Tensor:
    """CLIC-Explicit's cost (B,) of actions (B, A) for the corrections h (B, A) of actions `bases`
    (B, A): zero inside the desired set, growing with the distance out of it."""
    return (HALF_SPACE_WEIGHT * half_space_cost(actions, bases, h, e, anchor)
            + COUNTEREXAMPLE_WEIGHT * cone_cost(actions, bases, h, e, anchor, angle))


class CLICAgent(CorrectionLearner):
    """CLIC-Explicit on the D-COACH network: each step minimises `desired_set_cost` of its outputs."""

    def _loss(self, x: torch.Tensor, bases: torch.Tensor, h: torch.Tensor, current: bool = False) -> torch.Tensor:
        """The mean of `desired_set_cost` of the fitted outputs on x (B, ...)."""
        fitted = self.network.fitted(x)
        return desired_set_cost(fitted, bases, h, self.e, self.config.clic_anchor, self.config.clic_angle).mean()
