"""A D-COACH network that relearns from each correction itself, (observation, action, h), rather
than from a label fixed when the correction was given: the common part of BD-COACH
(`dcoach.bd_coach`) and CLIC (`dcoach.clic`).

Algorithm 2's schedule is kept: on a corrected step, one optimiser step on that correction alone,
then a batch update on N corrections drawn from the buffer, then the correction joins the buffer
(FIFO, at most K); every b steps a batch update as well, from k corrections on. What a step
minimises is the method's `_loss`. The label clip(a + e h) is still made and logged (the corrections
log and the summaries read it), but these learners do not fit it as such.
"""

from __future__ import annotations

import numpy as np
import torch

from dcoach.agent import DCoachAgent, LearnStats
from dcoach.credit import CreditedSteps
from dcoach.errors import ConfigError
from dcoach.networks import observations_to_tensor


class CorrectionLearner(DCoachAgent):
    """The D-COACH network taught from corrections kept whole; a subclass gives `_loss`."""

    keeps_corrections = True

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.e = torch.as_tensor(self.error_magnitude, dtype=torch.float32)
        """e, () or (A,): how far a correction moves the label, per dimension or for all."""

    def learn(self, observation: np.ndarray, action: np.ndarray, h: np.ndarray,
              credit: CreditedSteps | None = None) -> LearnStats:
        """Learn from the teacher's correction `h` (A,) of `action`, taken on `observation` (h = 0:
        no correction, only the periodic batch update; the observation is then unused)."""
        if credit is not None:
            raise ConfigError(f"{self.config.spec.title} learns each correction on the step it was given at: "
                              "credit assignment (--credit-window) is not built for it")
        updates_before = self.updates
        label = None
        if np.any(h):
            observations = np.asarray(observation)[None]
            bases = self.label_base(observations, np.asarray(action, dtype=np.float32)[None])
            corrections = np.asarray(h, dtype=np.float32)[None]
            label = self.label(bases[0], corrections[0])
            self._optimise(observations, bases, corrections, current=True)
            self._batch_update()
            self.buffer.append(observation, label, action=bases[0], h=corrections[0])
        self._after_step()
        return LearnStats(corrected=label is not None, label=label, updates=self.updates - updates_before)

    def learn_from_label(self, observation: np.ndarray | None, label: np.ndarray | None) -> LearnStats:
        """Refused: a label alone does not say which action it corrected, nor how."""
        raise ConfigError(f"{self.config.spec.title} learns from each correction's h and the action it corrected, "
                          "not from labels: feed it through learn(observation, action, h)")

    def learn_from_labels(self, observations: np.ndarray, labels: np.ndarray, weights: np.ndarray) -> LearnStats:
        """Refused, as `learn_from_label`."""
        return self.learn_from_label(None, None)

    def _batch_update(self) -> None:
        """One optimiser step of `_loss` on N corrections drawn from the buffer (from k on)."""
        if len(self.buffer) < self.config.buffer_min_size:
            return
        self._optimise(*self.buffer.draw_corrections(self.config.batch_size, self.rng))

    def _optimise(self, observations: np.ndarray, bases: np.ndarray, h: np.ndarray, current: bool = False) -> None:
        """One optimiser step of `_loss` on corrections h (B, A) of the fitted outputs `bases`
        (B, A) (`label_base`) on observations (B, ...); `current`: the correction just given."""
        loss = self._loss(observations_to_tensor(observations), torch.from_numpy(np.asarray(bases, np.float32)),
                          torch.from_numpy(np.asarray(h, np.float32)), current)
        self._set_learning_rate(self.optimizer)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()
        self.updates += 1

    def _loss(self, x: torch.Tensor, bases: torch.Tensor, h: torch.Tensor, current: bool = False) -> torch.Tensor:
        """The method's loss (a scalar) on network inputs x (B, ...), the fitted outputs (B, A) the
        corrections h (B, A) were given to (`current`: the one just given, else drawn from the buffer)."""
        raise NotImplementedError
