"""The corrections buffer B of Algorithm 2: (observation, label) pairs, first in first out, each
with a weight (1, except for the pairs a credited correction made: its share of that correction),
and, for a learner that relearns from the corrections themselves (BD-COACH, CLIC), the action each
label was made from and its h."""

from __future__ import annotations

import numpy as np

from dcoach.errors import ConfigError


class CorrectionsBuffer:
    """At most `capacity` pairs of an observation and a float label (A,).

    Images (H, W, C) are kept as uint8 (a 64x64x3 image takes 12 KiB, so K = 1000 takes 12 MiB),
    states (D,) as float32 (`dtype`); when full, the oldest pair is overwritten. With
    `keeps_corrections`, each pair also keeps the action (A,) its label was made from and the
    correction h (A,) that made it (`draw_corrections`).
    """

    def __init__(self, capacity: int, obs_shape: tuple[int, ...], action_size: int,
                 dtype: np.dtype | type = np.uint8, keeps_corrections: bool = False):
        if capacity < 1:
            raise ConfigError(f"buffer capacity must be at least 1, got {capacity}")
        self.capacity = capacity
        self.images = np.zeros((capacity, *obs_shape), dtype=dtype)
        self.labels = np.zeros((capacity, action_size), dtype=np.float32)
        self.weights = np.ones(capacity, dtype=np.float32)
        self.keeps_corrections = keeps_corrections
        self.actions = np.zeros((capacity, action_size), dtype=np.float32) if keeps_corrections else None
        """The actions (capacity, A) the labels were made from (None unless `keeps_corrections`)."""
        self.h = np.zeros((capacity, action_size), dtype=np.float32) if keeps_corrections else None
        """The corrections h (capacity, A) that made the labels (None unless `keeps_corrections`)."""
        self.size = 0
        self.next_index = 0  # where the next pair goes: the oldest pair once full

    def __len__(self) -> int:
        return self.size

    def append(self, image: np.ndarray, label: np.ndarray, weight: float = 1.0,
               action: np.ndarray | None = None, h: np.ndarray | None = None) -> None:
        """Store one pair (and its weight; with `keeps_corrections` the action (A,) and h (A,) it
        was made from, which are then required), evicting the oldest when full."""
        if self.keeps_corrections:
            if action is None or h is None:
                raise ConfigError("this corrections buffer keeps each label's action and h: give both")
            self.actions[self.next_index] = action
            self.h[self.next_index] = h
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

    def draw_corrections(self, count: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`count` corrections drawn uniformly with replacement: images (count, H, W, C), the
        actions (count, A) they corrected and their h (count, A); needs `keeps_corrections`."""
        if not self.keeps_corrections:
            raise ConfigError("this corrections buffer keeps labels only, not the actions and h they were made from")
        if self.size == 0:
            raise ConfigError("cannot sample from an empty corrections buffer")
        index = rng.integers(0, self.size, size=count)
        return self.images[index], self.actions[index], self.h[index]

    def state_dict(self) -> dict:
        """The buffer's contents as its slots are laid out, for checkpoints: images (size, ...),
        labels (size, A), weights (size,) of slots 0 to size - 1, and where the next pair goes.

        Slots rather than oldest first, because `draw` picks slots: a buffer restored from this
        draws the same pairs from the same generator as the one it was saved from. Only the
        `size` slots in use are kept (a buffer that has not filled uses slots 0 to size - 1).
        """
        state = {"layout": "slots", "capacity": self.capacity, "size": self.size, "next_index": self.next_index,
                 "images": self.images[:self.size].copy(), "labels": self.labels[:self.size].copy(),
                 "weights": self.weights[:self.size].copy()}
        if self.keeps_corrections:
            state.update(actions=self.actions[:self.size].copy(), h=self.h[:self.size].copy())
        return state

    def load_state_dict(self, state: dict) -> None:
        """Restore contents saved by `state_dict` into a buffer of the same capacity and shapes.

        A state saved oldest first (without a layout, as buffers were saved before; weights 1 if
        it has none) is re-appended in that order: its pairs and their eviction order come back,
        though not the slots they were in, so draws after it differ from the saved buffer's once
        it had filled.
        """
        if self.keeps_corrections and not {"actions", "h"} <= set(state):
            raise ConfigError("the saved corrections buffer keeps labels only; this one also needs the actions and h "
                              "they were made from (a session of another variant cannot be resumed into this one)")
        if state.get("layout") != "slots":
            self._load_oldest_first(state)
            return
        size, next_index = int(state["size"]), int(state["next_index"])
        images, labels, weights = (np.asarray(state[name]) for name in ("images", "labels", "weights"))
        if int(state["capacity"]) != self.capacity:
            raise ConfigError(f"the saved corrections buffer has capacity {state['capacity']}, this one "
                              f"{self.capacity}: restore it into a buffer of the same capacity (buffer_capacity)")
        if not (0 <= size <= self.capacity and 0 <= next_index < self.capacity
                and (size == self.capacity or next_index == size)):
            raise ConfigError(f"the saved corrections buffer is inconsistent: size {size}, next index {next_index} "
                              f"in a buffer of capacity {self.capacity}")
        shapes = {"images": (images.shape, (size, *self.images.shape[1:])),
                  "labels": (labels.shape, (size, *self.labels.shape[1:])), "weights": (weights.shape, (size,))}
        for name, (got, wanted) in shapes.items():
            if tuple(got) != wanted:
                raise ConfigError(f"the saved corrections buffer's {name} have shape {tuple(got)}, this buffer "
                                  f"needs {wanted}")
        self.images[:size], self.labels[:size], self.weights[:size] = images, labels, weights
        if self.keeps_corrections:
            for name, column in (("actions", self.actions), ("h", self.h)):
                saved = np.asarray(state[name])
                if saved.shape != (size, column.shape[1]):
                    raise ConfigError(f"the saved corrections buffer's {name} have shape {saved.shape}, this buffer "
                                      f"needs {(size, column.shape[1])}")
                column[:size] = saved
                column[size:max(size, self.size)] = 0.0
        # Slots this buffer used beyond the saved ones are cleared; untouched ones are left
        # alone, so that a large buffer's unused memory is never written.
        stale = slice(size, max(size, self.size))
        self.images[stale], self.labels[stale], self.weights[stale] = 0, 0.0, 1.0
        self.size, self.next_index = size, next_index

    def _load_oldest_first(self, state: dict) -> None:
        self.size = 0
        self.next_index = 0
        weights = state.get("weights", np.ones(len(state["labels"]), dtype=np.float32))
        for image, label, weight in zip(state["images"], state["labels"], weights):
            self.append(image, label, weight)
