"""The Enhanced D-COACH agent: Algorithm 2 of Perez-Dattari et al. (ICRA 2019) and its ablations.

Variant A: policy and autoencoder costs, the encoder frozen while the autoencoder reconstructs well
(the full method). Variant B: both costs, never frozen. Variant C: the policy cost only. Basic
D-COACH: the autoencoder pre-trained on the images of a demonstration (`pretrain_autoencoder`),
then the encoder frozen for good and the head alone learnt from corrections. The original COACH
(RBF features, no network) is `dcoach.coach.CoachAgent`. What each variant does is its spec in
`dcoach.variants`.

On state observations (D,) the network is the head alone, so only the variants without the
autoencoder (C, hg-dagger) apply.
"""

from __future__ import annotations

import copy
import math
from collections import deque
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar, NamedTuple

import numpy as np
import torch
from torch import nn

from dcoach.augmentation import random_shift
from dcoach.buffer import CorrectionsBuffer
from dcoach.config_io import config_from_dict, config_to_dict
from dcoach.credit import CreditedSteps
from dcoach.errors import ConfigError
from dcoach.networks import DCoachNetwork, NetworkConfig, images_to_tensor, observations_to_tensor, unit_bounds
from dcoach.variants import OfVariant, names, variant_spec

if TYPE_CHECKING:
    import gymnasium as gym

DATASET_CAPACITY = 30_000
"""A variant that keeps every label (hg-dagger) has a buffer of at least this many (50 minutes of
interventions at 10 Hz; an untouched buffer slot costs no memory)."""
SHIFT_STREAM = 1
"""The random shifts' generator is seeded with (seed, this): a stream apart from the buffer's draws."""
OPTIMIZERS = ("adam", "reference")
"""How an agent minimises its costs (AgentConfig.optimizer)."""


def parse_per_dimension(text: str) -> float | tuple[float, ...]:
    """'0.3' -> 0.3 (every dimension), '1,0.5,0.5' -> (1.0, 0.5, 0.5) (one per dimension)."""
    try:
        values = tuple(float(value) for value in text.split(","))
    except ValueError:
        raise ValueError(f"expected a number or comma-separated numbers, got {text!r}") from None
    return values[0] if len(values) == 1 else values


@dataclass(frozen=True)
class AgentConfig(OfVariant):
    """Hyperparameters of the D-COACH agent. Paper values where the paper gives them."""

    LEGACY_DEFAULTS: ClassVar[dict] = {"learning_rate_hold": 0.0, "ae_check_interval": 40, "random_shift": 0}
    """What a session saved before a setting existed had instead of today's default."""

    variant: str = "A"
    """The method: A, B, C or another. A, B and C are the paper's ablation: A, policy + AE costs with
    encoder freezing; B, both costs, never frozen; C, policy cost only. basic: basic D-COACH, a
    demonstration, the autoencoder pre-trained on it, then the head alone; coach: the original COACH,
    on RBF features of the state (with --obs state; its settings are the --coach-* options);
    hg-dagger: HG-DAgger, the teacher takes over while the agent strays (--teacher-takeover) and the
    network, without the autoencoder, learns the teacher's actions, every one kept (Kelly et al.
    2019); bd-coach: BD-COACH, a learned model of the teacher's h relabels the replayed images; clic:
    CLIC-Explicit, the policy is pulled into the set of actions each correction marks as desired (Li et
    al. 2025); both in docs/methods.md."""
    error_magnitude: float | tuple[float, ...] = field(default=0.3, metadata={"parse": parse_per_dimension})
    """e: how far a correction moves the label. In action units: one value for every dimension
    (--error-magnitude 0.3), or one per dimension, comma-separated (--error-magnitude 1,1,1)."""
    optimizer: str = "adam"
    """How the costs are minimised: adam or reference. adam: one Adam step on the sum of the policy
    and autoencoder costs; reference, as the authors' code: plain SGD on the policy cost (half the
    mean square error) and a separate Adam step on the autoencoder cost, both at the learning rate."""
    learning_rate: float = 2.5e-3
    """Learning rate at step 0. Why not the reference's 3e-3 with adam: docs/hyperparameters.md."""
    ae_learning_rate: float = 0.0
    """The autoencoder's Adam rate (optimizer reference). It follows the same schedule; 0:
    learning_rate, as in the reference code."""
    learning_rate_hold: float = 1200.0
    """Steps at the initial learning rate. Then it starts halving (1200: 2 minutes at 10 Hz)."""
    learning_rate_half_life: float = 400.0
    """Steps over which the learning rate halves. Halving starts once the hold is over (0: constant)."""
    learning_rate_floor: float = 5e-5
    """The lowest the learning rate decays to. It stops there so that a long session keeps learning."""
    buffer_capacity: int = 1000
    """K: the most pairs the buffer keeps. A pair is an image and its label (paper: 1000)."""
    buffer_min_size: int = 20
    """k: batch updates start at this many pairs. The paper's: 20."""
    replay_interval: int = 5
    """b: a batch update every this many steps. Every step counts, corrected or not (paper: 10)."""
    batch_size: int = 8
    """N: pairs sampled per batch update. The paper's: 8."""
    ae_threshold: float = 0.005
    """epsilon: the encoder freezes below this error. The error is the mean reconstruction error of
    the last ae_window batch updates, MSE per pixel in [0, 1] units; A only; chosen per task and
    scene."""
    ae_window: int = 10
    """Batch updates averaged for the freezing decision. 1: each batch's error alone, as the paper
    states it; the reference averages 50."""
    ae_check_interval: int = 0
    """Steps between freezing decisions (0: every update). 0 decides after every batch update, as the
    paper; the reference decides every 40 steps."""
    credit_window: float = field(default=0.0, metadata={"flag": "--credit-window"})
    """Credit assignment window [s] (0: none). Each correction is given alike to the steps between
    credit_start and this long before it, the original COACH's answer to a teacher's reaction delay;
    0: to the step it is given at alone, as D-COACH."""
    credit_start: float = field(default=0.2, metadata={"flag": "--credit-start"})
    """The shortest delay credit assignment credits [s]. TAMER's 0.2: no one reacts faster."""
    basic_learning_rate: float = 5e-4
    """basic: the head's learning rate at step 0. Its Adam rate in the interactive phase, with the
    half-life and floor of learning_rate."""
    demonstration_minutes: float = 2.0
    """basic: the opening demonstration [simulated min]. Teacher time, part of --minutes: the teacher
    drives the arm, and its images pre-train the autoencoder."""
    pretrain_batch_size: int = 32
    """basic: images per pre-training update. The autoencoder is pre-trained on the demonstration's
    images."""
    pretrain_window: int = 100
    """basic: updates per window of the settling test. Pre-training stops when the mean error of the
    last window improved on the window before by less than pretrain_tolerance."""
    pretrain_tolerance: float = 0.02
    """basic: relative improvement deemed settled. Measured between two windows of pretrain_window
    updates."""
    pretrain_max_updates: int = 4000
    """basic: the most pre-training updates. Pre-training stops there even if the error has not
    settled."""
    label_margin: float = 0.0
    """Label inset from the bounds [half-range]. Labels are kept this fraction of each action's
    half-range inside its bounds (0: at them, the paper's clip). A tanh head reaches a label at a
    bound only at an infinite pre-activation: a policy that a late or erring teacher keeps pushing
    to a bound saturates there and its gradient vanishes (docs/methods.md, teachers that err); a
    margin keeps every label within reach."""
    random_shift: int = 0
    """Random shift of batch images [px] (0: none). Each image a batch
    update draws from the buffer is padded by this many border pixels and cropped back at a random
    offset for the policy cost, as DrQ (pad 4), so that a thousand stored images are not learnt by
    heart; the autoencoder reconstructs them unshifted, and the image the policy acts on is never
    shifted (docs/teaching.md, encoder options)."""
    clic_anchor: float = 0.3
    """clic: start of the desired set / e h (gamma). The desired set of a correction h of
    action a begins at a + gamma e h along it, so that a policy that
    stays at a is not already inside it; the CLIC reference's 0.3 (docs/methods.md)."""
    clic_angle: float = 90.0
    """clic: counterexamples' angle to e h [deg]. Alpha, the angle between e h and the counterexamples. They bound the desired set to
    a cone about h of half this angle; 90 for a sign per dimension, whose true direction may be up to
    45 deg off h (the reference's 30 is for unit-vector corrections; docs/methods.md)."""
    network: NetworkConfig = field(default_factory=NetworkConfig)
    """Sizes of the networks."""

    def __post_init__(self) -> None:
        spec = variant_spec(self.variant)  # ConfigError for an unknown variant
        if isinstance(self.error_magnitude, list):  # as JSON keeps a tuple
            object.__setattr__(self, "error_magnitude", tuple(self.error_magnitude))
        magnitudes = self.error_magnitude if isinstance(self.error_magnitude, tuple) else (self.error_magnitude,)
        if not magnitudes or not all(isinstance(e, (int, float)) and e > 0 for e in magnitudes):
            raise ConfigError(f"agent error_magnitude must be > 0 (one value, or one per action dimension), "
                              f"got {self.error_magnitude}")
        positive = {"learning_rate": self.learning_rate,
                    "basic_learning_rate": self.basic_learning_rate,
                    "buffer_capacity": self.buffer_capacity, "buffer_min_size": self.buffer_min_size,
                    "replay_interval": self.replay_interval, "batch_size": self.batch_size,
                    "ae_window": self.ae_window,
                    "pretrain_batch_size": self.pretrain_batch_size, "pretrain_window": self.pretrain_window,
                    "pretrain_max_updates": self.pretrain_max_updates}
        for name, value in positive.items():
            if not value > 0:
                raise ConfigError(f"agent {name} must be > 0, got {value}")
        if self.buffer_min_size > self.buffer_capacity:
            raise ConfigError(f"agent buffer_min_size (k, {self.buffer_min_size}) must be at most buffer_capacity "
                              f"(K, {self.buffer_capacity}): batch updates start when the buffer holds k pairs, and it "
                              f"never holds more than K")
        if self.credit_window:
            if not spec.credit_assignment:
                credited = ", ".join(names(lambda other: other.credit_assignment))
                raise ConfigError("credit assignment (--credit-window) spreads corrections over past steps: it is "
                                  f"built for the D-COACH variants ({credited}), not {self.variant}")
            if not (math.isfinite(self.credit_window) and self.credit_window > 0
                    and 0.0 <= self.credit_start <= self.credit_window):
                raise ConfigError(f"credit assignment needs credit_window > 0 s and credit_start in [0, credit_window], "
                                  f"got credit_window {self.credit_window}, credit_start {self.credit_start}")
        elif not (math.isfinite(self.credit_window) and self.credit_window == 0):
            raise ConfigError(f"credit_window must be a number of seconds >= 0 (0: no credit assignment), "
                              f"got {self.credit_window}")
        if not 0.0 <= self.label_margin < 1.0:
            raise ConfigError(f"agent label_margin must be a fraction of the action's half-range in [0, 1) (0: labels "
                              f"reach the bounds), got {self.label_margin}")
        if self.random_shift < 0:
            raise ConfigError(f"agent random_shift must be a number of pixels >= 0 (0: no augmentation), "
                              f"got {self.random_shift}")
        if not (0.0 <= self.clic_anchor < 1.0 and 0.0 < self.clic_angle < 180.0):
            raise ConfigError(f"clic_anchor must be in [0, 1) and clic_angle in (0, 180) degrees, got "
                              f"{self.clic_anchor} and {self.clic_angle}")
        if self.optimizer not in OPTIMIZERS:
            raise ConfigError(f"unknown optimizer {self.optimizer!r}; allowed: {', '.join(OPTIMIZERS)}")
        if self.ae_threshold < 0 or self.ae_check_interval < 0:
            raise ConfigError("agent ae_threshold and ae_check_interval must be >= 0, got "
                              f"{self.ae_threshold}, {self.ae_check_interval}")
        if spec.demonstrates and not (math.isfinite(self.demonstration_minutes) and self.demonstration_minutes > 0):
            raise ConfigError(f"{spec.title} needs demonstration_minutes > 0, got {self.demonstration_minutes}")
        if self.demonstration_minutes < 0 or self.pretrain_tolerance < 0:
            raise ConfigError("agent demonstration_minutes and pretrain_tolerance must be >= 0, got "
                              f"{self.demonstration_minutes}, {self.pretrain_tolerance}")
        if min(self.learning_rate_hold, self.learning_rate_half_life, self.learning_rate_floor,
               self.ae_learning_rate) < 0:
            raise ConfigError("agent learning_rate_hold, learning_rate_half_life, learning_rate_floor and "
                              "ae_learning_rate must be "
                              f">= 0, got {self.learning_rate_hold}, {self.learning_rate_half_life}, "
                              f"{self.learning_rate_floor}, {self.ae_learning_rate}")

    def learning_rate_at(self, step: int, autoencoder: bool = False) -> float:
        """The learning rate at agent step `step` (of the autoencoder's own optimiser if `autoencoder`)."""
        base = getattr(self, self.spec.learning_rate)
        if autoencoder and self.ae_learning_rate:
            base = self.ae_learning_rate
        if self.learning_rate_half_life == 0:
            return base
        decayed = base * 0.5 ** (max(0.0, step - self.learning_rate_hold) / self.learning_rate_half_life)
        return max(self.learning_rate_floor, decayed)

    @property
    def freezes_encoder(self) -> bool:
        """Whether the encoder may be frozen (variant A with epsilon > 0)."""
        return self.spec.freezes and self.ae_threshold > 0

    def to_dict(self) -> dict:
        return config_to_dict(self)

    @classmethod
    def from_dict(cls, values: dict) -> "AgentConfig":
        return config_from_dict(cls, values)


@dataclass
class LearnStats:
    """What one call of `DCoachAgent.learn` did."""

    corrected: bool
    """Whether h was non-zero, so a label was made and stored."""
    label: np.ndarray | None
    """The label y = clip(a + e h) (A,), or None without a correction."""
    updates: int
    """Optimiser steps taken."""
    credited: "LabelledSteps | None" = None
    """With credit assignment: the labelled steps the correction was credited to (None: the current
    step alone, with `label`)."""


class LabelledSteps(NamedTuple):
    """What one credited correction stored: observations (n, ...), labels (n, A), weights (n,),
    and the actions (n, A) the agent had taken on them (None where only the labels are known)."""

    observations: np.ndarray
    labels: np.ndarray
    weights: np.ndarray
    actions: np.ndarray | None = None


@dataclass
class PretrainStats:
    """What `DCoachAgent.pretrain_autoencoder` did."""

    images: int
    """Images it was trained on."""
    updates: int
    """Autoencoder updates taken."""
    ae_error: float
    """Mean reconstruction error (MSE per pixel, [0, 1] units) over the last pretrain_window updates."""
    settled: bool
    """Whether it stopped because the error settled (False: pretrain_max_updates was reached)."""

    def to_dict(self) -> dict:
        return {"images": self.images, "updates": self.updates, "ae_error": self.ae_error, "settled": self.settled}


class DCoachAgent:
    """A D-COACH learner for image observations (H, W, C) uint8, or states (D,) float32 (variant C
    only), and actions (A,) within [action_low, action_high] per dimension (default [-1, 1]^A)."""

    keeps_corrections: ClassVar[bool] = False
    """Whether its buffer keeps each label's action and h too (a learner that relearns from them)."""

    def __init__(self, obs_shape: tuple[int, ...], action_size: int,
                 config: AgentConfig = AgentConfig(), seed: int = 0,
                 action_low: np.ndarray | None = None, action_high: np.ndarray | None = None):
        if not config.spec.network:
            raise ConfigError(f"DCoachAgent learns variants {', '.join(names(lambda spec: spec.network))}, not "
                              f"{config.variant!r}; COACH is dcoach.coach.CoachAgent (dcoach.make_agent picks the learner)")
        config.spec.check_observation("state" if len(obs_shape) == 1 else "image")
        if config.random_shift and len(obs_shape) == 1:
            raise ConfigError(f"random_shift {config.random_shift} shifts images; state observations have no pixels "
                              f"to shift: use random_shift 0 with them")
        self.config = config
        self.obs_shape = tuple(int(v) for v in obs_shape)
        self.action_size = int(action_size)
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed)
            self.network = DCoachNetwork(self.obs_shape, self.action_size, config.network, action_low, action_high)
        if isinstance(config.error_magnitude, tuple) and len(config.error_magnitude) != self.action_size:
            raise ConfigError(f"error_magnitude gives e for {len(config.error_magnitude)} action dimensions; this "
                              f"task has {self.action_size}: give one value for all, or {self.action_size}")
        low, high = self.network.action_low, self.network.action_high
        # [-1, 1] everywhere keeps the scalar clip bounds, so that labels are what they were before bounds existed.
        self.label_low, self.label_high = (-1.0, 1.0) if unit_bounds(low, high) else (low, high)
        if config.label_margin:
            inset = config.label_margin * (np.asarray(self.label_high) - np.asarray(self.label_low)) / 2
            self.label_low = np.asarray(self.label_low + inset, dtype=np.float32)
            self.label_high = np.asarray(self.label_high - inset, dtype=np.float32)
        self.error_magnitude = (np.asarray(config.error_magnitude, dtype=np.float32)
                                if isinstance(config.error_magnitude, tuple) else config.error_magnitude)
        """e (A,) float32 per dimension, or one float for all."""
        if config.optimizer == "reference":
            # The authors' code: SGD on the policy cost over encoder and head, Adam on the autoencoder's.
            self.optimizer = torch.optim.SGD(self.network.parameters(), lr=config.learning_rate)
            ae_parameters = [] if not self.network.has_autoencoder else (
                list(self.network.encoder.parameters()) + list(self.network.decoder.parameters()))
            self.ae_optimizer: torch.optim.Optimizer | None = (
                torch.optim.Adam(ae_parameters, lr=config.learning_rate_at(0, autoencoder=True), fused=True)
                if ae_parameters else None)
        else:
            # fused: one kernel for all parameters, the fastest Adam on CPU for a network this small.
            self.optimizer = torch.optim.Adam(self.network.parameters(), lr=config.learning_rate, fused=True)
            self.ae_optimizer = None
        capacity = (max(config.buffer_capacity, DATASET_CAPACITY) if config.spec.keeps_every_label
                    else config.buffer_capacity)
        self.buffer = CorrectionsBuffer(capacity, self.obs_shape, self.action_size,
                                        dtype=np.float32 if len(self.obs_shape) == 1 else np.uint8,
                                        keeps_corrections=self.keeps_corrections)
        self.rng = np.random.default_rng(seed)
        self.shift_rng = np.random.default_rng([seed, SHIFT_STREAM])
        """The random shifts' own generator: with the shift on, the buffer draws the pairs it draws without."""
        self.step = 0
        self.encoder_frozen = False
        self.ae_errors: deque[float] = deque(maxlen=config.ae_window)
        self.updates = 0
        self.pretrained: PretrainStats | None = None
        """basic: what the autoencoder's pre-training did, once it has been done."""

    @classmethod
    def from_spaces(cls, observation_space: gym.spaces.Box, action_space: gym.spaces.Box, config: AgentConfig,
                    coach: object = None, seed: int = 0) -> "DCoachAgent":
        """The learner of a variant's spec (`VariantSpec.learner`) for images (H, W, C) or states (D,)
        of `observation_space` and actions within `action_space`'s bounds (COACH's `coach` settings unused)."""
        del coach
        return cls(tuple(observation_space.shape), int(action_space.shape[0]), config, seed=seed,
                   action_low=action_space.low, action_high=action_space.high)

    @property
    def policy(self) -> DCoachNetwork:
        """What a policy checkpoint holds (`dcoach.save_policy`)."""
        return self.network

    @property
    def has_autoencoder(self) -> bool:
        """Whether the network has an encoder and decoder (images; not D-COACH on states)."""
        return self.network.has_autoencoder

    # -- acting -------------------------------------------------------------------------------
    def act(self, observation: np.ndarray) -> np.ndarray:
        """The policy's action (A,) float32 within the bounds for one image (H, W, C) uint8 or state (D,)."""
        return self.network.act(observation)

    def reconstruct(self, observation: np.ndarray) -> np.ndarray:
        """The autoencoder's reconstruction of one image, as uint8 (H, W, C)."""
        with torch.no_grad():
            image = self.network.reconstruct(images_to_tensor(observation[None]))[0]
        return (image.permute(1, 2, 0).numpy() * 255.0 + 0.5).astype(np.uint8)

    @property
    def ae_error(self) -> float:
        """Mean reconstruction error (MSE per pixel in [0, 1] units) of the recent batches, or NaN."""
        return float(np.mean(self.ae_errors)) if self.ae_errors else math.nan

    # -- learning (Algorithm 2) ---------------------------------------------------------------
    def label(self, action: np.ndarray, h: np.ndarray) -> np.ndarray:
        """The label y = clip(a + e h) (A,) float32 for a correction h of the action a, clipped to the
        action bounds (label_margin inside them)."""
        return np.clip(np.asarray(action, dtype=np.float32) + self.error_magnitude * np.asarray(h, dtype=np.float32),
                       self.label_low, self.label_high)

    def label_base(self, observations: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """What labels (n, A) start from for actions (n, A) taken on observations (n, ...): the actions
        themselves, or under the clipped action mapping the head's unclipped outputs on the
        observations, as the reference makes them (an action at a bound is where its output was cut)."""
        if not self.network.clipped:
            return np.asarray(actions, dtype=np.float32)
        with torch.no_grad():
            return self.network.fitted(observations_to_tensor(np.asarray(observations))).numpy()

    def correction_label(self, observation: np.ndarray, action: np.ndarray, h: np.ndarray) -> np.ndarray:
        """The label (A,) float32 of a correction h of `action`, taken on `observation`: `label` from
        `label_base`."""
        return self.label(self.label_base(np.asarray(observation)[None], np.asarray(action)[None])[0], h)

    def learn(self, observation: np.ndarray, action: np.ndarray, h: np.ndarray,
              credit: CreditedSteps | None = None) -> LearnStats:
        """Learn from the teacher's correction `h` (A,) of `action`, taken on `observation`.

        Call once per environment step, with h = 0 when the teacher gave no correction. `credit`:
        the past steps a correction is credited to (credit assignment), each labelled from its own
        action; None: the current step alone.
        """
        if credit is None or not np.any(h):
            return self.learn_from_label(observation, self.correction_label(observation, action, h) if np.any(h) else None)
        label = self.correction_label(observation, action, h)
        bases = self.label_base(np.asarray(credit.observations), np.asarray(credit.actions))
        labels = np.stack([self.label(base, h) for base in bases])
        stats = self.learn_from_labels(credit.observations, labels, credit.weights)
        stats.label = label
        stats.credited = stats.credited._replace(actions=np.asarray(credit.actions, dtype=np.float32))
        return stats

    def learn_from_labels(self, observations: np.ndarray, labels: np.ndarray, weights: np.ndarray) -> LearnStats:
        """One step of Algorithm 2 for a credited correction: its labelled steps (n, ...), (n, A)
        with their weights (n,) summing to 1 get one weighted update and go to the buffer with
        their weights. Feeding a session's logged credited labels through this repeats it."""
        updates_before = self.updates
        labels = np.asarray(labels, dtype=np.float32)
        weights = np.asarray(weights, dtype=np.float32)
        self._update(observations, labels, with_autoencoder=False, weights=weights)
        self._batch_update()
        for observation, label, weight in zip(observations, labels, weights):
            self.buffer.append(observation, label, float(weight))
        self._after_step()
        return LearnStats(corrected=True, label=None, updates=self.updates - updates_before,
                          credited=LabelledSteps(np.asarray(observations), labels, weights))

    def learn_from_label(self, observation: np.ndarray, label: np.ndarray | None) -> LearnStats:
        """One step of Algorithm 2 with its label already made (None: the step was not corrected).

        Feeding a session's logged labels through this, step by step, repeats its learning: that
        is how a recorded session is replayed offline.
        """
        updates_before = self.updates
        if label is not None:
            label = np.asarray(label, dtype=np.float32)
            self._update(observation[None], label[None], with_autoencoder=False)
            self._batch_update()
            self.buffer.append(observation, label)
        self._after_step()
        return LearnStats(corrected=label is not None, label=label, updates=self.updates - updates_before)

    def _after_step(self) -> None:
        """The periodic batch update, the step count, and the reference's freezing schedule."""
        if self.step % self.config.replay_interval == 0:
            self._batch_update()
        self.step += 1
        if (self.config.freezes_encoder and self.config.ae_check_interval
                and self.step % self.config.ae_check_interval == 0):
            self._decide_freezing()

    def _decide_freezing(self) -> None:
        """Freeze the encoder while the mean error of the last ae_window batch updates is below
        epsilon, unfreeze it as soon as it is not (variant A)."""
        self.encoder_frozen = (len(self.ae_errors) == self.ae_errors.maxlen
                               and self.ae_error < self.config.ae_threshold)

    def _batch_update(self) -> None:
        """A policy step on N buffer pairs, with an autoencoder step while the encoder is unfrozen.

        While frozen, the reconstruction error is still measured on every batch (a decoder pass,
        no step), so that the encoder unfreezes as soon as the images stop being reconstructed well.
        """
        if len(self.buffer) < self.config.buffer_min_size:
            return
        images, labels, weights = self.buffer.draw(self.config.batch_size, self.rng)
        self._update(images, labels, with_autoencoder=self.config.uses_autoencoder,
                     weights=None if np.all(weights == weights[0]) else weights, policy_images=self.augment(images))
        if self.config.freezes_encoder and not self.config.ae_check_interval:
            self._decide_freezing()

    def augment(self, images: np.ndarray) -> np.ndarray:
        """A batch of buffer images (B, H, W, C) as a batch update's policy cost sees them: randomly
        shifted (`random_shift`, DrQ) from the agent's shift generator, or as they are. The
        autoencoder reconstructs them as they are: in a 3-minute reacher session that held out
        at 0.025 where shifting its images too held out at 0.045 (docs/teaching.md)."""
        if not self.config.random_shift:
            return images
        return random_shift(images, self.config.random_shift, self.shift_rng)

    def _update(self, images: np.ndarray, labels: np.ndarray, with_autoencoder: bool,
                weights: np.ndarray | None = None, policy_images: np.ndarray | None = None) -> None:
        """One optimiser step of the policy cost (and the autoencoder cost) on observations (B, ...);
        weights (B,): the policy cost is the weighted mean of the pairs' errors (None: the mean);
        policy_images: what the policy cost sees instead of `images` (shifted ones; the autoencoder
        reconstructs `images`), None or `images` itself: the same."""
        if self.config.optimizer == "reference":
            self._reference_update(images, labels, with_autoencoder, weights, policy_images)
            return
        apart = policy_images is not None and policy_images is not images
        x, latent, action, train_encoder = self._policy_forward(policy_images if apart else images)
        loss = self._policy_cost(action, labels, weights)
        if with_autoencoder:
            # Trained while unfrozen; when frozen the error is still measured for the decision.
            with torch.set_grad_enabled(train_encoder):
                if apart:  # the encoder's own pass over the images as they are
                    x = observations_to_tensor(images)
                    latent = self.network.encoder(x)
                ae_loss = nn.functional.mse_loss(self.network.decoder(latent), x)
            self.ae_errors.append(float(ae_loss.detach()))
            if train_encoder:
                loss = loss + ae_loss
        self._set_learning_rate(self.optimizer)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()
        self.updates += 1

    def _policy_forward(self, images: np.ndarray) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, bool]:
        """(input x, latent, the fitted output (`DCoachNetwork.to_fitted`), whether the encoder trains) for observations
        (B, ...); the encoder's graph is kept only while it is unfrozen."""
        x = observations_to_tensor(images)
        train_encoder = not self.encoder_frozen
        with torch.set_grad_enabled(train_encoder):
            latent = self.network.encoder(x)
        return x, latent, self.network.to_fitted(self.network.head_output(latent)), train_encoder

    @staticmethod
    def _policy_cost(action: torch.Tensor, labels: np.ndarray, weights: np.ndarray | None) -> torch.Tensor:
        """The mean square error of actions (B, A) against labels (B, A), each pair's weighted by
        weights (B,) relative to their sum (None: alike)."""
        if weights is None:
            return nn.functional.mse_loss(action, torch.from_numpy(labels))
        errors = ((action - torch.from_numpy(labels)) ** 2).mean(dim=1)
        share = torch.from_numpy(np.asarray(weights, dtype=np.float32))
        return (errors * share).sum() / share.sum()

    def _reference_update(self, images: np.ndarray, labels: np.ndarray, with_autoencoder: bool,
                          weights: np.ndarray | None = None, policy_images: np.ndarray | None = None) -> None:
        """The reference code's update: an SGD step on half the policy's mean square error (on
        `policy_images` if given), then (while unfrozen) an Adam step on the autoencoder's error on
        `images`, each from its own forward pass."""
        seen = images if policy_images is None else policy_images
        x, _, action, train_encoder = self._policy_forward(seen)
        if seen is not images:
            x = observations_to_tensor(images)  # what the autoencoder reconstructs
        loss = 0.5 * self._policy_cost(action, labels, weights)
        self._set_learning_rate(self.optimizer)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()
        if with_autoencoder and self.ae_optimizer is not None:
            with torch.set_grad_enabled(train_encoder):
                ae_loss = nn.functional.mse_loss(self.network.reconstruct(x), x)
            self.ae_errors.append(float(ae_loss.detach()))
            if train_encoder:
                self._set_learning_rate(self.ae_optimizer, autoencoder=True)
                self.ae_optimizer.zero_grad(set_to_none=True)
                ae_loss.backward()
                self.ae_optimizer.step()
        self.updates += 1

    def _set_learning_rate(self, optimizer: torch.optim.Optimizer, autoencoder: bool = False) -> None:
        for group in optimizer.param_groups:
            group["lr"] = self.config.learning_rate_at(self.step, autoencoder)

    # -- basic D-COACH: pre-training ------------------------------------------------------------
    def pretrain_autoencoder(self, images: np.ndarray) -> PretrainStats:
        """Basic D-COACH's step 2: train the autoencoder alone on a demonstration's images
        (n, H, W, C) uint8 until its error settles, then freeze the encoder for good (step 3 learns
        the head alone). Batches are drawn with the agent's generator, so this is reproducible."""
        if not self.network.has_autoencoder:
            raise ConfigError("pre-training needs image observations (the network has no autoencoder)")
        if len(images) == 0:
            raise ConfigError("cannot pre-train the autoencoder on an empty demonstration")
        config = self.config
        window = config.pretrain_window
        parameters = list(self.network.encoder.parameters()) + list(self.network.decoder.parameters())
        optimizer = torch.optim.Adam(parameters, lr=config.learning_rate, fused=True)
        errors: list[float] = []
        settled = False
        while len(errors) < config.pretrain_max_updates:
            index = self.rng.integers(0, len(images), size=config.pretrain_batch_size)
            x = images_to_tensor(images[index])
            loss = nn.functional.mse_loss(self.network.reconstruct(x), x)
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            errors.append(float(loss.detach()))
            if len(errors) >= 2 * window and len(errors) % window == 0:
                recent, before = np.mean(errors[-window:]), np.mean(errors[-2 * window:-window])
                if before - recent < config.pretrain_tolerance * before:
                    settled = True
                    break
        self.encoder_frozen = True
        self.ae_errors = deque(errors[-config.ae_window:], maxlen=config.ae_window)
        self.pretrained = PretrainStats(images=len(images), updates=len(errors),
                                        ae_error=float(np.mean(errors[-window:])), settled=settled)
        return self.pretrained

    # -- state ----------------------------------------------------------------------------------
    def state_dict(self) -> dict:
        """Everything needed to continue learning exactly: weights, optimiser, buffer, counters, RNG.

        A deep copy: the optimiser's state_dict shares its live tensors, which would otherwise keep
        changing (and be shared with any agent that loads them).
        """
        return copy.deepcopy({
            "config": self.config.to_dict(),
            "obs_shape": self.obs_shape,
            "action_size": self.action_size,
            "network": self.network.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "ae_optimizer": self.ae_optimizer.state_dict() if self.ae_optimizer is not None else None,
            "buffer": self.buffer.state_dict(),
            "rng": self.rng.bit_generator.state,
            "shift_rng": self.shift_rng.bit_generator.state,
            "step": self.step,
            "updates": self.updates,
            "encoder_frozen": self.encoder_frozen,
            "ae_errors": list(self.ae_errors),
            "pretrained": self.pretrained.to_dict() if self.pretrained is not None else None,
        })

    def load_state_dict(self, state: dict) -> None:
        """Restore a state saved by `state_dict` into an agent of the same shapes and config."""
        self.network.load_state_dict(state["network"])
        self.optimizer.load_state_dict(state["optimizer"])
        if self.ae_optimizer is not None:
            self.ae_optimizer.load_state_dict(state["ae_optimizer"])
        self.buffer.load_state_dict(state["buffer"])
        self.rng.bit_generator.state = state["rng"]
        if "shift_rng" in state:  # a state saved before the shift existed never drew from it
            self.shift_rng.bit_generator.state = state["shift_rng"]
        self.step = state["step"]
        self.updates = state["updates"]
        self.encoder_frozen = state["encoder_frozen"]
        self.ae_errors = deque(state["ae_errors"], maxlen=self.config.ae_window)
        pretrained = state.get("pretrained")
        self.pretrained = PretrainStats(**pretrained) if pretrained is not None else None
