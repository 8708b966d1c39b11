"""The corrections buffer B of Algorithm 2: (observation, label) pairs, first in first out, each
with a weight (1, except for the pairs a credited correction made: its share of that correction)."""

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
        self.weights = np.ones(capacity, dtype=np.float32)
        self.size = 0
        self.next_index = 0  # where the next pair goes: the oldest pair once full

    def __len__(self) -> int:
        return self.size

    def append(self, image: np.ndarray, label: np.ndarray, weight: float = 1.0) -> None:
        """Store one pair (and its weight), evicting the oldest when full."""
        self.images[self.next_index] = image
        self.labels[self.next_index] = label
        self.weights[self.next_index] = weight
        self.next_index = (self.next_index + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def _order(self) -> np.ndarray:
        start = self.next_index if self.size == self.capacity else 0
        return (start + np.arange(self.size)) % self.capacity

    def ordered(self) -> tuple[np.ndarray, np.ndarray]:
        """All stored pairs, oldest first: images (n, H, W, C), labels (n, A)."""
        order = self._order()
        return self.images[order], self.labels[order]

    def sample(self, count: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """`count` pairs drawn uniformly with replacement: images (count, H, W, C), labels (count, A)."""
        images, labels, _ = self.draw(count, rng)
        return images, labels

    def draw(self, count: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """As `sample`, with the pairs' weights (count,) too."""
        if self.size == 0:
            raise ConfigError("cannot sample from an empty corrections buffer")
        index = rng.integers(0, self.size, size=count)
        return self.images[index], self.labels[index], self.weights[index]

    def state_dict(self) -> dict:
        """The buffer's contents, for checkpoints."""
        order = self._order()
        return {"capacity": self.capacity, "images": self.images[order], "labels": self.labels[order],
                "weights": self.weights[order]}

    def load_state_dict(self, state: dict) -> None:
        """Restore contents saved by `state_dict` (oldest first; a buffer saved without weights has 1s)."""
        self.size = 0
        self.next_index = 0
        weights = state.get("weights", np.ones(len(state["labels"]), dtype=np.float32))
        for image, label, weight in zip(state["images"], state["labels"], weights):
            self.append(image, label, weight)
