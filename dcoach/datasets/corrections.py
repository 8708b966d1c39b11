"""A LeRobot dataset as what a learner is fed offline: a corrections log (the columns of
`dcoach.session.store.SessionStore.corrections`) and the number of agent steps it spans.

A dataset this testbed exported gives back its session's own log: each labelled frame at the
agent step it was learnt at. Another project's dataset (an image, or a state, and an action of the
task's sizes) is read as its actions say: where it flags interventions (`intervention`, or
`complementary_info.is_intervention`), the teacher's actions on those frames are the labels, as
HG-DAgger learns them; without such flags every frame's action is a demonstrator's, and every
frame a label. Each frame is one agent step. A learner of corrections h (COACH) needs the
dataset's h (`complementary_info.h`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dcoach.datasets.reader import LeRobotFrames
from dcoach.errors import DatasetError

INTERVENTION_COLUMNS = ("intervention", "complementary_info.is_intervention")
H_COLUMN = "complementary_info.h"
LABEL_COLUMN = "complementary_info.label"


@dataclass
class DatasetCorrections:
    """What a replay feeds a fresh agent (`tasks.replay.replay_corrections`)."""

    corrections: dict[str, np.ndarray]
    """agent_step, step (n,), image (n, *obs_shape), action, h, label (n, A), weight (n,)."""
    agent_steps: int
    demonstration: np.ndarray | None
    """basic D-COACH's demonstration images (m, H, W, C), where the dataset marks them."""
    source: str
    """How the labels were found: 'session' (this testbed's export), 'interventions' or 'actions'."""


def _flag(frames: LeRobotFrames, names: tuple[str, ...]) -> np.ndarray | None:
    for name in names:
        if name in frames.columns:
            return np.asarray(frames.columns[name]).reshape(frames.frames).astype(bool)
    return None


def _image_key(frames: LeRobotFrames, image_key: str | None) -> str:
    if image_key is not None:
        if image_key not in frames.image_keys:
            raise DatasetError(f"{frames.directory} has no image {image_key!r}; its images: "
                               f"{', '.join(frames.image_keys) or 'none'}")
        return image_key
    if len(frames.image_keys) != 1:
        found = ", ".join(frames.image_keys) if frames.image_keys else "none"
        raise DatasetError(f"{frames.directory}: the policy sees one camera image, and the dataset has "
                           f"{len(frames.image_keys)} ({found}): choose one with --image-key")
    return frames.image_keys[0]


def _observations(frames: LeRobotFrames, obs_shape: tuple[int, ...], image_key: str | None) -> np.ndarray:
    """Every frame's observation in the shape the task's policy takes."""
    if len(obs_shape) == 3:
        key = _image_key(frames, image_key)
        shape = tuple(frames.feature(key)["shape"])
        height, width, channels = obs_shape
        if shape[:2] != (height, width) and shape[1:] != (height, width):
            raise DatasetError(f"{frames.directory}: its image {key} is {'x'.join(map(str, shape))}, the task's policy "
                               f"sees {height}x{width}x{channels}: export or resize the images to that size")
        images = frames.images(key)
        if images.shape[1:3] != (height, width):
            raise DatasetError(f"{frames.directory}: the frames of {key} are {images.shape[1]}x{images.shape[2]}, "
                               f"the task's policy sees {height}x{width}")
        if channels == 1:
            images = images[..., :1]  # a grey task's frames are written as RGB with equal channels
        return images
    if "observation.state" not in frames.columns:
        raise DatasetError(f"{frames.directory}: the task's policy observes a state of {obs_shape[0]} values and the "
                           f"dataset has no observation.state (its features: {', '.join(frames.info['features'])})")
    states = np.asarray(frames.columns["observation.state"], dtype=np.float32).reshape(frames.frames, -1)
    if states.shape[1:] != obs_shape:
        raise DatasetError(f"{frames.directory}: its observation.state has {states.shape[1]} values, the task's policy "
                           f"observes {obs_shape[0]}")
    return states


def dataset_corrections(frames: LeRobotFrames, obs_shape: tuple[int, ...], action_size: int, learns_from: str,
                        image_key: str | None = None) -> DatasetCorrections:
    """The corrections log of `frames` for a policy of observation `obs_shape` and `action_size`
    actions that learns from `learns_from` ('labels' or 'h'); DatasetError saying what is
    missing if the dataset cannot give it."""
    if "action" not in frames.columns:
        raise DatasetError(f"{frames.directory} has no action feature (its features: "
                           f"{', '.join(frames.info['features'])})")
    actions = np.asarray(frames.columns["action"], dtype=np.float32).reshape(frames.frames, -1)
    if actions.shape[1] != action_size:
        raise DatasetError(f"{frames.directory}: its action has {actions.shape[1]} dimensions, the task's {action_size}")
    own = frames.metadata is not None and LABEL_COLUMN in frames.columns
    has_h = H_COLUMN in frames.columns
    if learns_from == "h" and not has_h:
        raise DatasetError(f"{frames.directory}: COACH learns from corrections h, and the dataset has none "
                           f"(no {H_COLUMN}); train a variant that learns from labels on it")
    observations = _observations(frames, obs_shape, image_key)
    h = (np.asarray(frames.columns[H_COLUMN], dtype=np.float32).reshape(frames.frames, -1).astype(np.int8)
         if has_h else np.zeros_like(actions, dtype=np.int8))
    demonstration = None
    if own:
        labels = np.asarray(frames.columns[LABEL_COLUMN], dtype=np.float32).reshape(frames.frames, -1)
        rows = np.flatnonzero(~np.isnan(labels).any(axis=1))
        agent_step = np.asarray(frames.columns["complementary_info.agent_step"], dtype=np.int64).reshape(-1)
        agent_steps = int(frames.metadata["agent_steps"])
        source = "session"
        demonstrated = _flag(frames, ("complementary_info.demonstration",))
        if demonstrated is not None and demonstrated.any() and frames.metadata.get("pretrained", True):
            demonstration = observations[demonstrated]
    else:
        intervention = _flag(frames, INTERVENTION_COLUMNS)
        if intervention is not None:
            rows, source = np.flatnonzero(intervention), "interventions"
            if not len(rows):
                raise DatasetError(f"{frames.directory}: its intervention flags are all false, so it holds no "
                                   "teacher's action to learn from")
        else:
            rows, source = np.arange(frames.frames), "actions"
        labels = actions
        agent_step = np.arange(frames.frames, dtype=np.int64)
        agent_steps = frames.frames
    corrections = {"agent_step": agent_step[rows], "step": rows.astype(np.int64), "image": observations[rows],
                   "action": actions[rows], "h": h[rows], "label": labels[rows],
                   "weight": np.ones(len(rows), dtype=np.float32)}
    return DatasetCorrections(corrections, agent_steps, demonstration, source)
