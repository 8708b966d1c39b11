"""BD-COACH: D-COACH with a learned model of the teacher that relabels the replayed images.

The reference is the `BD_COACH` agent of the CLIC repository (github.com/clic-webpage/CLIC,
`src/agents/BD_COACH.py`). A teacher model H(o, a) learns to predict the correction h the teacher
gives to action a on observation o, from the buffer's (o, a, h); a replayed observation is
labelled afresh as pi(o) + e H(o, pi(o)), what the teacher would say of the policy's action now,
instead of the label its correction made of an older action. The correction just given is
learnt with its own label clip(a + e h).

H reads the encoder's latent (shared with the policy head, as every D-COACH variant shares it
with its autoencoder) and the action; its cost trains the encoder beside the policy's, so the
encoder learns from a target that says where the teacher's action lies. docs/methods.md.
"""

from __future__ import annotations

import copy

import numpy as np
import torch
from torch import nn

from dcoach.agent import AgentConfig
from dcoach.correction_learner import CorrectionLearner


class TeacherModel(nn.Module):
    """H: latent (B, D) and action (B, A) in the head's [-1, 1] units -> predicted h (B, A)."""

    def __init__(self, latent_size: int, action_size: int, hidden: tuple[int, ...]):
        super().__init__()
        layers: list[nn.Module] = []
        previous = latent_size + action_size
        for units in hidden:
            layers += [nn.Linear(previous, units), nn.ReLU()]
            previous = units
        layers.append(nn.Linear(previous, action_size))  # linear, as the reference: h is regressed
        self.layers = nn.Sequential(*layers)

    def forward(self, latent: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.layers(torch.cat([latent, action], dim=1))


class BDCoachAgent(CorrectionLearner):
    """BD-COACH on the D-COACH network: the policy and the teacher model H, one optimiser for both."""

    def __init__(self, obs_shape: tuple[int, ...], action_size: int, config: AgentConfig = AgentConfig(),
                 seed: int = 0, action_low: np.ndarray | None = None, action_high: np.ndarray | None = None):
        super().__init__(obs_shape, action_size, config, seed, action_low, action_high)
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed + 1)  # not the policy's initial weights again
            self.teacher_model = TeacherModel(self.network.latent_size, self.action_size,
                                              tuple(self.config.network.hidden_units))
        self.optimizer.add_param_group({"params": list(self.teacher_model.parameters())})
        self._low = torch.as_tensor(self.label_low, dtype=torch.float32)
        self._high = torch.as_tensor(self.label_high, dtype=torch.float32)

    def predicted_h(self, observations: torch.Tensor, fitted: torch.Tensor) -> torch.Tensor:
        """H's prediction (B, A) of the teacher's h for fitted outputs (B, A) on network inputs (B, ...)."""
        return self.teacher_model(self.network.encoder(observations).flatten(1), self._unit(fitted))

    def _unit(self, fitted: torch.Tensor) -> torch.Tensor:
        """H sees actions in the head's tanh units, whatever the bounds (`DCoachNetwork.to_head_units`)."""
        return self.network.to_head_units(fitted)

    def _loss(self, x: torch.Tensor, bases: torch.Tensor, h: torch.Tensor, current: bool = False) -> torch.Tensor:
        """The policy's squared error against its labels plus H's against the corrections h.
        Labels: clip(a + e h) for the correction just given (`current`), else the relabel
        clip(pi(o) + e H(o, pi(o))) of the policy's own output, H held fixed for it."""
        latent = self.network.encoder(x).flatten(1)
        fitted = self.network.to_fitted(self.network.head(latent))
        with torch.no_grad():
            step = h if current else self.teacher_model(latent, self._unit(fitted))
            labels = torch.clamp((bases if current else fitted) + self.e * step, self._low, self._high)
        policy_cost = nn.functional.mse_loss(fitted, labels)
        teacher_cost = nn.functional.mse_loss(self.teacher_model(latent, self._unit(bases)), h)
        return policy_cost + teacher_cost

    def state_dict(self) -> dict:
        """DCoachAgent's state and the teacher model's weights."""
        return {**super().state_dict(), "teacher_model": copy.deepcopy(self.teacher_model.state_dict())}

    def load_state_dict(self, state: dict) -> None:
        super().load_state_dict(state)
        self.teacher_model.load_state_dict(state["teacher_model"])
