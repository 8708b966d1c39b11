"""The networks of Enhanced D-COACH: a convolutional encoder shared by the policy head and a decoder.

Architecture of the authors' reference implementation: three 3x3 convolutions of stride 2 with
16, 8 and 4 filters (a 64x64 image becomes 8x8x4 = 256 latent values; leaky rectifiers here, so
that no latent channel dies, and pixels centred on 0 at the encoder's input), a decoder mirroring them
with transposed convolutions and a sigmoid output, and a head of two 300-unit tanh layers with a
tanh output. Sizes are derived from the observation shape, so any image size divisible by 8 works.
A 1-D observation shape (a low-dimensional state) makes a network of the head alone: no encoder
(an identity) and no decoder. Actions lie in per-dimension bounds [low, high] (default [-1, 1]): the
head's tanh output t is mapped onto them (NetworkConfig.action_mapping) as low + (t + 1)(high - low) / 2
("scaled") or as clip(t, low, high) ("clipped", the reference's); on [-1, 1] both leave t as it is.
The head reads the latent flattened (the reference's), or as keypoints (NetworkConfig.encoder_output):
a spatial softmax over each feature map gives the expected image position of what it responds to.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import torch
from torch import nn

from dcoach.errors import ConfigError

ACTION_MAPPINGS = ("scaled", "clipped")
"""How the head's tanh output t becomes an action within [low, high] (NetworkConfig.action_mapping)."""
ENCODER_OUTPUTS = ("flatten", "keypoints")
"""What the policy head reads of the encoder's latent (NetworkConfig.encoder_output)."""


@dataclass(frozen=True)
class NetworkConfig:
    """Sizes of the D-COACH networks."""

    conv_filters: tuple[int, ...] = (16, 8, 4)
    """Filters of each stride-2 3x3 convolution of the encoder."""
    hidden_units: tuple[int, ...] = (300, 300)
    """Units of each tanh layer of the policy head."""
    negative_slope: float = 0.1
    """Slope of the encoder's leaky ReLUs below 0. 0 makes them plain ReLUs, whose channels can die
    while teaching (docs/hyperparameters.md)."""
    centred_input: bool = True
    """Encoder input in [-1, 1] (True) or [0, 1]. A pixel p is seen as 2 p - 1 (True) or as p (False,
    the reference's); the decoder reconstructs p either way."""

    action_mapping: str = "scaled"
    """The tanh onto the bounds: scaled or clipped. For bounds other than [-1, 1] (the car's gas and
    brake); scaled: low + (t + 1)(high - low) / 2 of the head's tanh t, all its range spread over the
    bounds; clipped, as the reference code: t clipped to the bounds when acting, and labels made from t
    and fitted by it, so that e is in t's units (docs/car-racing.md, the action mapping)."""

    encoder_output: str = "flatten"
    """What the head reads: flatten or keypoints. flatten: every latent value, as
    the paper; keypoints: a spatial softmax per feature map and its expected (x, y) in [-1, 1], 2 values
    a map (Levine et al. 2016), which say where things are in the image, as the arm's actions do. The
    decoder reads the latent itself either way (docs/teaching.md, encoder options)."""
    keypoint_maps: int = 0
    """Maps for keypoints (0: the latent's own). The feature maps the keypoints are taken from; 0: those
    (2 x the last of conv_filters values); K > 0: K maps a 1x1 convolution makes of the latent first,
    as robomimic's default image encoder (32)."""

    LEGACY_DEFAULTS: ClassVar[dict] = {"negative_slope": 0.0, "centred_input": False, "action_mapping": "scaled",
                                       "encoder_output": "flatten", "keypoint_maps": 0}
    """What a stored network made before a setting existed had instead of today's default."""

    def __post_init__(self) -> None:
        if not 0.0 <= self.negative_slope < 1.0:
            raise ConfigError(f"negative_slope must be in [0, 1) (0: plain ReLUs), got {self.negative_slope}")
        if self.action_mapping not in ACTION_MAPPINGS:
            raise ConfigError(f"unknown action_mapping {self.action_mapping!r}; allowed: {', '.join(ACTION_MAPPINGS)}")
        if self.encoder_output not in ENCODER_OUTPUTS:
            raise ConfigError(f"unknown encoder_output {self.encoder_output!r}; allowed: {', '.join(ENCODER_OUTPUTS)}")
        if self.keypoint_maps < 0:
            raise ConfigError(f"keypoint_maps must be >= 0 (0: one keypoint per latent feature map), "
                              f"got {self.keypoint_maps}")
        if self.keypoint_maps and self.encoder_output != "keypoints":
            raise ConfigError(f"keypoint_maps {self.keypoint_maps} sets the keypoint head's maps: it needs "
                              f"encoder_output keypoints, not {self.encoder_output}")


def images_to_tensor(images: np.ndarray | torch.Tensor) -> torch.Tensor:
    """uint8 images (B, H, W, C) in [0, 255] -> float tensor (B, C, H, W) in [0, 1]."""
    tensor = torch.as_tensor(images)
    return tensor.permute(0, 3, 1, 2).to(torch.float32).div_(255.0)


def observations_to_tensor(observations: np.ndarray | torch.Tensor) -> torch.Tensor:
    """A batch of observations as the network's input: uint8 images (B, H, W, C) as
    `images_to_tensor` makes them, float states (B, D) as float32 (B, D) unchanged."""
    if observations.ndim == 4:
        return images_to_tensor(observations)
    return torch.as_tensor(np.asarray(observations, dtype=np.float32))


class Encoder(nn.Module):
    """Stride-2 convolutions with (leaky) rectifiers: images (B, C, H, W) in [0, 1] -> latent
    (B, F, H / 2^n, W / 2^n); `centred` maps the pixels to [-1, 1] first."""

    def __init__(self, channels: int, filters: Sequence[int], negative_slope: float = 0.0, centred: bool = False):
        super().__init__()
        self.centred = centred
        layers: list[nn.Module] = []
        previous = channels
        for count in filters:
            layers.append(nn.Conv2d(previous, count, kernel_size=3, stride=2, padding=1))
            # A rectified latent too: in a supervised check on reacher images a ReLU latent regressed
            # the target with a test MSE of 0.0047 against 0.0072 behind a sigmoid latent (3000
            # steps, AE on). Leaky (see NetworkConfig.negative_slope) so that channels cannot die.
            layers.append(nn.LeakyReLU(negative_slope) if negative_slope else nn.ReLU())
            previous = count
        self.layers = nn.Sequential(*layers)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        # Centred inputs condition the first convolution's steps better: all-positive pixels move
        # every weight of a filter the same way.
        return self.layers(x * 2.0 - 1.0 if self.centred else x)


class Decoder(nn.Module):
    """Transposed convolutions mirroring the encoder: latent -> image (B, C, H, W) in [0, 1]."""

    def __init__(self, channels: int, filters: Sequence[int]):
        super().__init__()
        layers: list[nn.Module] = []
        sizes = list(reversed(filters)) + [channels]
        for index in range(len(filters)):
            layers.append(
                nn.ConvTranspose2d(sizes[index], sizes[index + 1], kernel_size=3, stride=2,
                                   padding=1, output_padding=1)
            )
            layers.append(nn.Sigmoid() if index == len(filters) - 1 else nn.ReLU())
        self.layers = nn.Sequential(*layers)

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        return self.layers(z)


class SpatialSoftmax(nn.Module):
    """Feature maps (B, C, H, W) -> keypoints (B, 2K): per map, a softmax over its H x W positions
    (at a learnt temperature) and the expected position under it, x (columns, -1 at the left edge's
    pixel centre, +1 at the right's) then y (rows, -1 at the top, +1 at the bottom), map by map.
    `maps` > 0: a 1x1 convolution first turns the C maps into K = maps; 0: K = C, the maps themselves.

    Levine, Finn, Darrell and Abbeel (2016), "End-to-end training of deep visuomotor policies";
    Finn et al. (2016), "Deep spatial autoencoders for visuomotor learning".
    """

    def __init__(self, channels: int, height: int, width: int, maps: int = 0):
        super().__init__()
        self.projection: nn.Module = nn.Conv2d(channels, maps, kernel_size=1) if maps else nn.Identity()
        # log of the softmax's temperature, learnt as Levine et al.'s alpha (1 at the start)
        self.log_temperature = nn.Parameter(torch.zeros(()))
        ys, xs = torch.meshgrid(torch.linspace(-1.0, 1.0, height), torch.linspace(-1.0, 1.0, width), indexing="ij")
        self.register_buffer("grid", torch.stack([xs.reshape(-1), ys.reshape(-1)], dim=1), persistent=False)
        """(H W, 2): each position's (x, y)."""

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        maps = self.projection(features).flatten(2)  # (B, K, H W)
        attention = torch.softmax(maps * torch.exp(-self.log_temperature), dim=-1)
        return (attention @ self.grid).flatten(1)  # (B, K, 2) -> (B, 2K): x0, y0, x1, y1, ...


class PolicyHead(nn.Module):
    """Fully connected tanh layers: flattened latent (B, D) -> action (B, A) in [-1, 1]."""

    def __init__(self, latent_size: int, action_size: int, hidden: Sequence[int]):
        super().__init__()
        layers: list[nn.Module] = []
        previous = latent_size
        for units in hidden:
            layers += [nn.Linear(previous, units), nn.Tanh()]
            previous = units
        layers += [nn.Linear(previous, action_size), nn.Tanh()]
        self.layers = nn.Sequential(*layers)

    def forward(self, latent: torch.Tensor) -> torch.Tensor:
        return self.layers(latent)


def action_bounds(action_size: int, low: Sequence[float] | np.ndarray | None = None,
                  high: Sequence[float] | np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(low (A,), high (A,)) float32 of actions of size A, [-1, 1] where not given; ConfigError
    unless both have A finite entries with low < high."""
    low = np.full(action_size, -1.0, np.float32) if low is None else np.asarray(low, dtype=np.float32).reshape(-1)
    high = np.full(action_size, 1.0, np.float32) if high is None else np.asarray(high, dtype=np.float32).reshape(-1)
    if low.shape != (action_size,) or high.shape != (action_size,):
        raise ConfigError(f"action bounds must have {action_size} entries each, got {low.size} and {high.size}")
    if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high)) and np.all(low < high)):
        raise ConfigError(f"action bounds must be finite with low < high per dimension, got {low} and {high}")
    return low, high


def unit_bounds(low: np.ndarray, high: np.ndarray) -> bool:
    """Whether every dimension's bounds are [-1, 1] (the tanh's own range: nothing to map)."""
    return bool(np.all(low == -1.0) and np.all(high == 1.0))


class DCoachNetwork(nn.Module):
    """Encoder, decoder and policy head for images of shape (H, W, C) and actions of size A within
    [action_low, action_high] per dimension (default [-1, 1]); for states of shape (D,), the head
    alone (`encoder` is an identity, `decoder` is None)."""

    def __init__(self, obs_shape: tuple[int, ...], action_size: int,
                 config: NetworkConfig = NetworkConfig(), action_low: Sequence[float] | None = None,
                 action_high: Sequence[float] | None = None):
        super().__init__()
        self.obs_shape = tuple(obs_shape)
        self.action_size = action_size
        self.config = config
        self.action_low, self.action_high = action_bounds(action_size, action_low, action_high)
        self.bounded = not unit_bounds(self.action_low, self.action_high)
        """Whether the head's output is mapped onto bounds other than [-1, 1] (for [-1, 1] it is
        used as it is, so that those networks compute exactly what they did before bounds existed)."""
        self.clipped = self.bounded and config.action_mapping == "clipped"
        """Whether actions are the head's output clipped to the bounds (the reference's mapping)."""
        self._offset = torch.from_numpy((self.action_high + self.action_low) / 2)
        self._scale = torch.from_numpy((self.action_high - self.action_low) / 2)
        self._low, self._high = torch.from_numpy(self.action_low), torch.from_numpy(self.action_high)
        if len(self.obs_shape) == 1:
            if config.encoder_output != "flatten":
                raise ConfigError(f"encoder_output {config.encoder_output} reads an image encoder's feature maps; a "
                                  f"network for state observations has none: use encoder_output flatten with them")
            self.encoder: nn.Module = nn.Identity()
            self.decoder: nn.Module | None = None
            self.readout: nn.Module = nn.Flatten()
            self.latent_size = self.obs_shape[0]
            self.head = PolicyHead(self.latent_size, action_size, config.hidden_units)
            return
        if len(self.obs_shape) != 3:
            raise ConfigError(f"observation shape must be (H, W, C) for images or (D,) for states, "
                              f"got {self.obs_shape}")
        height, width, channels = obs_shape
        factor = 2 ** len(config.conv_filters)
        if height % factor or width % factor:
            raise ConfigError(
                f"image size {height}x{width} must be divisible by {factor} "
                f"(one halving per convolution of {config.conv_filters}); 64x64 is the default")
        self.encoder = Encoder(channels, config.conv_filters, config.negative_slope, config.centred_input)
        self.decoder = Decoder(channels, config.conv_filters)
        with torch.no_grad():
            latent = self.encoder(torch.zeros(1, channels, height, width))
        self.latent_size = int(latent.numel())
        """Values of the latent (what the decoder reads)."""
        # Flatten has no parameters, so a flattening network's weights are named as before keypoints existed.
        self.readout = (SpatialSoftmax(latent.shape[1], latent.shape[2], latent.shape[3], config.keypoint_maps)
                        if config.encoder_output == "keypoints" else nn.Flatten())
        """Latent (B, F, h, w) -> what the head reads (B, D): flattened, or keypoints."""
        with torch.no_grad():
            head_input = self.readout(latent)
        self.head = PolicyHead(int(head_input.shape[1]), action_size, config.hidden_units)

    @property
    def has_autoencoder(self) -> bool:
        """Whether the network has an encoder and a decoder (image observations)."""
        return self.decoder is not None

    def to_bounds(self, t: torch.Tensor) -> torch.Tensor:
        """The head's output (B, A) in [-1, 1] -> actions (B, A) in the bounds: low + (t + 1)(high - low) / 2
        (scaled), or t clipped to them (clipped)."""
        if self.clipped:
            return torch.clamp(t, self._low, self._high)
        return t * self._scale + self._offset if self.bounded else t

    def to_fitted(self, t: torch.Tensor) -> torch.Tensor:
        """The head's output (B, A) -> what the policy cost compares with labels (B, A): the action
        (scaled), or t itself (clipped: the reference fits the unclipped tanh, so that a label at a
        bound still pulls an output beyond it)."""
        return t if self.clipped else self.to_bounds(t)

    def head_output(self, latent: torch.Tensor) -> torch.Tensor:
        """The encoder's latent (B, F, h, w), or states (B, D) -> the head's tanh output (B, A), read
        through `readout`."""
        return self.head(self.readout(latent))
    def to_head_units(self, fitted: torch.Tensor) -> torch.Tensor:
        """Fitted outputs (B, A) (`to_fitted`) -> the head's tanh units (B, A), [-1, 1] for an action
        within the bounds: `to_fitted` undone (the scaled mapping's; the clipped one fits t itself)."""
        if self.bounded and not self.clipped:
            return (fitted - self._offset) / self._scale
        return fitted

    def policy(self, x: torch.Tensor) -> torch.Tensor:
        """Images (B, C, H, W) in [0, 1], or states (B, D) -> actions (B, A) within the bounds."""
        return self.to_bounds(self.head_output(self.encoder(x)))

    def reconstruct(self, x: torch.Tensor) -> torch.Tensor:
        """Images (B, C, H, W) in [0, 1] -> reconstructions of the same shape."""
        if self.decoder is None:
            raise ConfigError("a network for state observations has no autoencoder to reconstruct with")
        return self.decoder(self.encoder(x))

    def fitted(self, x: torch.Tensor) -> torch.Tensor:
        """Images (B, C, H, W) in [0, 1], or states (B, D) -> the outputs (B, A) labels are made from
        and fitted to (`to_fitted`)."""
        return self.to_fitted(self.head_output(self.encoder(x)))

    def act(self, observation: np.ndarray) -> np.ndarray:
        """The action (A,) float32 within the bounds for one uint8 image (H, W, C) or one state (D,)."""
        with torch.no_grad():
            return self.policy(observations_to_tensor(np.asarray(observation)[None]))[0].numpy()
