"""The corrections buffer B of Algorithm 2: (observation, label) pairs, first in first out."""

from __future__ import annotations

import numpy as np

from dcoach.errors import ConfigError


class CorrectionsBuffer:
    """At most `capacity` pairs of an observation and a float label (A,).

    Images (H, W, C) are kept as uint8 (a 64x64x3 image takes 12 KiB, so K = 1000 takes 12 MiB),
    states (D,) as float32 (`dtype`); when full, the oldest pair is overwritten.
    """

    def __init__(self, capacity: int, obs_shape: tuple[int, ...], action_size: int,
                 dtype: np.dtype | type = np.uint8):
        if capacity < 1:
            raise ConfigError(f"buffer capacity must be at least 1, got {capacity}")
        self.capacity = capacity
        self.images = np.zeros((capacity, *obs_shape), dtype=dtype)
        self.labels = np.zeros((capacity, action_size), dtype=np.float32)
        self.size = 0
        self.next_index = 0  # where the next pair goes: the oldest pair once full

    def __len__(self) -> int:
        return self.size

    def append(self, image: np.ndarray, label: np.ndarray) -> None:
        """Store one pair, evicting the oldest when full."""
        self.images[self.next_index] = image
        self.labels[self.next_index] = label
        self.next_index = (self.next_index + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def ordered(self) -> tuple[np.ndarray, np.ndarray]:
        """All stored pairs, oldest first: images (n, H, W, C), labels (n, A)."""
        start = self.next_index if self.size == self.capacity else 0
        order = (start + np.arange(self.size)) % self.capacity
        return self.images[order], self.labels[order]

    def sample(self, count: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """`count` pairs drawn uniformly with replacement: images (count, H, W, C), labels (count, A)."""
        if self.size == 0:
            raise ConfigError("cannot sample from an empty corrections buffer")
        index = rng.integers(0, self.size, size=count)
        return self.images[index], self.labels[index]

    def state_dict(self) -> dict:
        """The buffer's contents, for checkpoints."""
        images, labels = self.ordered()
        return {"capacity": self.capacity, "images": images.copy(), "labels": labels.copy()}

    def load_state_dict(self, state: dict) -> None:
        """Restore contents saved by `state_dict` (oldest first)."""
        self.size = 0
        self.next_index = 0
        for image, label in zip(state["images"], state["labels"]):
            self.append(image, label)
