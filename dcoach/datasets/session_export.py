"""A teaching session's folder as a LeRobotDataset v3.0: one dataset episode per session episode.

A session folder keeps every step's executed action, the policy's own action, the oracle's
action, h, whether the teacher drove and the agent step (`SessionRecord`), and the corrections
log keeps the labels. A simulated session's folder does not keep every step's image: the images
are regenerated, each episode reset with its seed and the recorded actions stepped through a
fresh environment, which rebuilds the world exactly (a resumed session relies on the same). A
session on a world that cannot be rewound (the real arm) recorded every step's observation in
its folder as it went (`dcoach.session.frames`), and those are read instead; there must be one
for every step. Either way, every image that the corrections log also holds is checked against it.

Per frame (N = the session's steps):

    observation.images.<camera>            the policy's image (video), for an image observation
    observation.state                      the state (D,) float32: the policy's observation with
                                           --obs state, the env's state alongside an image where it has one
    action                                 the action executed (A,)
    complementary_info.policy_action       the policy's own action (A,), NaN where it did not act
    complementary_info.teacher_action      the simulated teacher's (oracle's) action (A,), NaN where none
    complementary_info.h                   the correction h (A,) in {-1, 0, 1}, 0 where none
    complementary_info.label               the label learnt (A,): clip(a + e h), or the teacher's action
                                           on a takeover step; NaN where none
    complementary_info.is_intervention     the teacher's action was executed (HG-DAgger takeover,
    intervention                           demonstration): HIL-SERL's and LeRobot's DAgger convention
    complementary_info.demonstration       a step of basic D-COACH's opening demonstration
    complementary_info.agent_step          the agent step the label was given at
    next.reward, next.cost                 the step's reward and cost (NaN for a task without a cost)
    next.done, next.success                the episode ended with the step; it ended in success
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dcoach.config_io import config_from_dict
from dcoach.datasets.writer import Column, write_dataset
from dcoach.errors import DatasetError, DCoachError
from dcoach.registry import task_spec
from dcoach.session.contract import action_names, camera_name, teachable
from dcoach.session.frames import FrameLog, FrameRecording
from dcoach.session.outputs import SUMMARY_FILE
from dcoach.session.record import SessionRecord, episode_seed
from dcoach.session.store import SessionStore

EXPORT_FORMAT = "dcoach-lerobot-export"
EXPORT_VERSION = 1


@dataclass
class StepObservations:
    """What each step of a session observed, one row per step: regenerated or recorded."""

    observations: np.ndarray
    """The observation each action was chosen on (N, *obs_shape)."""
    states: np.ndarray | None
    """The env's state (N, D) float32 beside an image observation, where the env reports one."""
    recorded: bool
    """Whether they were recorded as the session went (a world that cannot be rewound), not regenerated."""


def replay_observations(env: Any, seed: int, record: SessionRecord) -> StepObservations:
    """Step `env` through the session's episodes (each reset with its seed) with the recorded
    actions, keeping the observation before each step (as a session on the real arm records it)."""
    log = FrameLog()
    recording = FrameRecording(env, log)
    current = None
    for episode, action in zip(record.episode, record.action):
        if episode != current:
            recording.reset(seed=episode_seed(seed, episode))
            current = episode
        recording.step(np.asarray(action, dtype=np.float32))
    rows = log.take()
    if rows is None:
        raise DatasetError("a session without steps has no observations to regenerate")
    return StepObservations(rows["observation"], rows.get("state"), recorded=False)


def recorded_observations(store: SessionStore, record: SessionRecord) -> StepObservations:
    """The observations a session on a world that cannot be rewound recorded in its folder;
    DatasetError unless there is one for every step of its record."""
    rows = store.frames()
    frames, steps = len(rows.get("observation", ())), len(record.time)
    if frames != steps:
        raise DatasetError(f"{store.directory}: the session's world cannot be rewound, so its images are the frames "
                           f"its folder recorded, and it holds {frames} of them for {steps} steps (a part of it was "
                           "taught by a version that did not record them, or in simulation): it cannot be exported")
    return StepObservations(rows["observation"], rows.get("state"), recorded=True)


def _ran_on_a_device(directory: Path) -> bool:
    """Whether the session's summary names the devices of a real world (a session saved before
    such sessions recorded their frames says so only there)."""
    try:
        return json.loads((directory / SUMMARY_FILE).read_text()).get("device") is not None
    except (OSError, ValueError, AttributeError):
        return False


def _check_against_log(observed: StepObservations, corrections: dict[str, np.ndarray], directory: Path) -> int:
    """Raise DatasetError unless every logged correction's image equals the step's observation;
    returns how many were compared."""
    if not corrections:
        return 0
    steps = corrections["step"].astype(np.int64)
    for row, step in enumerate(steps):
        if not np.array_equal(observed.observations[step], corrections["image"][row]):
            if observed.recorded:
                raise DatasetError(f"{directory}: the frame its folder recorded for step {step} differs from the "
                                   "image its corrections log kept: the recorded frames are damaged or out of step")
            raise DatasetError(f"{directory}: the observation regenerated for step {step} differs from the one its "
                               "corrections log kept: the environment did not replay the session exactly, so its "
                               "images cannot be regenerated")
    return len(steps)


def _episode_lengths(record: SessionRecord) -> list[int]:
    lengths: list[int] = []
    previous = None
    for episode in record.episode:
        if episode != previous:
            lengths.append(0)
            previous = episode
        lengths[-1] += 1
    return lengths


def export_session(directory: str | Path, out: str | Path, codec: str = "lossless",
                   exporter: str | None = None) -> dict[str, Any]:
    """Write the session in `directory` as a LeRobotDataset v3.0 in `out` (which must not hold
    one already); `exporter`: the code version doing it, kept in the metadata. Returns a summary:
    frames, episodes, corrections, the observations checked against the log."""
    directory, out = Path(directory), Path(out)
    store, state = SessionStore.open(directory)
    record = SessionRecord.from_state(state["record"])
    if not record.time:
        raise DatasetError(f"{directory}: the session has no steps to export")
    if not record.has_step_actions:
        raise DatasetError(f"{directory}: this session was saved before session folders kept every step's actions, "
                           "so its frames cannot be regenerated; a session taught with this version can be exported")
    settings = store.manifest["settings"]
    if settings["agent"].get("credit_window"):
        raise DatasetError(f"{directory}: the session assigned credit (--credit-window): a correction's labels lie "
                           "on several earlier frames with weights, which the dataset's one label a frame cannot "
                           "hold; export a session taught without credit assignment")
    spec = task_spec(store.task)
    try:
        env = spec.make_env(config=config_from_dict(spec.env_config, settings["env"]),
                            task=config_from_dict(spec.task_config, settings["task"]))
    except (KeyError, DCoachError) as error:
        raise DatasetError(f"{directory}: the session's environment cannot be made again: {error}") from error
    # The task's env (in simulation) gives the rate, names and camera; only a session that
    # recorded no frames is replayed through it.
    recorded = store.records_frames or store.frame_chunks > 0
    if not recorded and _ran_on_a_device(directory):
        raise DatasetError(f"{directory}: the session ran on the real arm, a world that cannot be rewound, and was "
                           "taught by a version that did not record its frames: its images are not in the folder "
                           "and cannot be regenerated by replaying it")
    try:
        world = teachable(env)
        observed = (recorded_observations(store, record) if recorded
                    else replay_observations(env, int(store.manifest["seed"]), record))
        fps = 1.0 / world.control_period
        names = action_names(env)
        camera = camera_name(env)
    finally:
        env.close()
    corrections = store.corrections()
    checked = _check_against_log(observed, corrections, directory)

    steps = len(record.time)
    size = len(record.action[0])
    label = np.full((steps, size), np.nan, dtype=np.float32)
    if corrections:
        label[corrections["step"].astype(np.int64)] = corrections["label"]
    lengths = _episode_lengths(record)
    ends = np.cumsum(lengths) - 1
    done = np.zeros(steps, dtype=bool)
    success = np.zeros(steps, dtype=bool)
    ended = {episode: succeeded for episode, _, _, succeeded in record.episode_ends}
    for end in ends:
        episode = record.episode[end]
        done[end] = episode in ended
        success[end] = bool(ended.get(episode, False))
    intervention = np.asarray(record.intervention, dtype=bool)

    def vector(values: list) -> np.ndarray:  # (N, A) float32
        return np.asarray(values, dtype=np.float32).reshape(steps, size)

    columns: dict[str, Column] = {}
    images: dict[str, np.ndarray] = {}
    if observed.observations.ndim == 4:
        images[f"observation.images.{camera}"] = observed.observations
        if observed.states is not None:
            columns["observation.state"] = Column(observed.states)
    else:
        columns["observation.state"] = Column(observed.observations.astype(np.float32).reshape(steps, -1))
    columns |= {
        "action": Column(vector(record.action), names),
        "complementary_info.policy_action": Column(vector(record.policy_action), names),
        "complementary_info.teacher_action": Column(vector(record.teacher_action), names),
        "complementary_info.h": Column(vector(record.h), names),
        "complementary_info.label": Column(label, names),
        "complementary_info.is_intervention": Column(intervention),
        "intervention": Column(intervention.copy()),
        "complementary_info.demonstration": Column(np.asarray(record.demonstration, dtype=bool)),
        "complementary_info.agent_step": Column(np.asarray(record.agent_step, dtype=np.int64)),
        "next.reward": Column(np.asarray(record.reward, dtype=np.float32)),
        "next.cost": Column(np.asarray(record.cost, dtype=np.float32)),
        "next.done": Column(done),
        "next.success": Column(success),
    }
    manifest = store.manifest
    metadata = {"format": EXPORT_FORMAT, "version": EXPORT_VERSION, "task": store.task,
                "variant": settings["agent"]["variant"], "seed": manifest["seed"],
                "agent_seed": manifest["agent_seed"], "teacher_seed": manifest["teacher_seed"],
                "preset": manifest.get("preset"), "commit": manifest.get("commit"), "exported_by": exporter,
                "agent_steps": int(state["agent"]["step"]), "pretrained": state["agent"].get("pretrained") is not None,
                "session": str(directory), "settings": settings}
    write_dataset(out, fps=fps, episode_lengths=lengths, task=f"{spec.name}: {spec.summary}", columns=columns,
                  images=images, robot_type=spec.name, codec=codec, extra_metadata=metadata)
    return {"dataset": str(out), "session": str(directory), "task": store.task, "frames": steps,
            "episodes": len(lengths), "corrections": int(np.sum(record.corrected)),
            "interventions": int(intervention.sum()), "images_checked_against_log": checked,
            "images": "recorded" if observed.recorded else "regenerated",
            "video": codec if images else None}
