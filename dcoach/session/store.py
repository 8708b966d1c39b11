"""A teaching session's folder: its settings, its saved state, and the log of every correction.

    DIR/session.json        what the session is: task, seeds, settings (written once)
    DIR/state.pt            the whole teaching state at the last save (replaced atomically)
    DIR/corrections/N.npz   the corrections log, one chunk per save that had new corrections
    DIR/frames/N.npz        on a world that cannot be rewound (the real arm): the observation
                            (and the state beside an image) of every step, one compressed chunk
                            per save that had new steps (a simulated session's are regenerated)
    DIR/demonstration.npz   basic D-COACH: the demonstration's images the autoencoder was pre-trained
                            on (written once, by the first save after the pre-training)
    DIR/summary.json, costs.csv, policy.pt   the --out files, kept current

state.pt is the commit point: it names how many chunks of each log belong to it, so a chunk
written by a save that was killed before its state.pt landed is ignored (and rewritten by the
next save), and the frames kept are those of the steps the state's record holds.
It also holds each chunk's SHA-256 (and the demonstration's), and its own zip archive's checksums
are checked on load, so a damaged state, log or demonstration is refused on resume instead of
being taught on and saved over.
"""

from __future__ import annotations

import hashlib
import io
import json
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from dcoach.atomic_files import write_atomically
from dcoach.checkpoint import read_torch_file, torch_bytes, verify_archive
from dcoach.errors import FolderError, SessionError
from dcoach.folders import check_writable, refuse_kind
from dcoach.session.loop import StepEvent
from dcoach.session.pending import PendingRows

SESSION_FORMAT = "dcoach-session"
SESSION_VERSION = 1
MANIFEST_FILE = "session.json"
STATE_FILE = "state.pt"
LOG_DIR = "corrections"
FRAMES_DIR = "frames"
DEMONSTRATION_FILE = "demonstration.npz"
MANIFEST_FIELDS: dict[str, type | tuple[type, ...]] = {"task": str, "seed": int, "agent_seed": int,
                                                       "teacher_seed": int, "settings": dict}
"""What every session.json holds, and of which type."""


@dataclass
class CorrectionLog(PendingRows):
    """Every correction of a session, kept in memory until the next save writes it out.

    An observer of the session's steps: on each corrected step it keeps the agent step, the
    session time, h, the label, the action and the image it was given on, and weight 1. A
    credited correction (credit assignment) is one row per step it was given to, each with that
    step's image, action, label and weight, and the agent step and time of the correction.
    """

    def on_step(self, event: StepEvent) -> None:
        if event.label is None:
            return
        common = {"step": event.step, "agent_step": event.agent_step, "time": event.time,
                  "h": np.asarray(event.h, dtype=np.int8)}
        if event.credited is None:
            self.pending.append({**common, "label": np.asarray(event.label, dtype=np.float32),
                                 "action": np.asarray(event.action, dtype=np.float32),
                                 "image": np.array(event.observation),  # uint8 images, float32 states
                                 "weight": np.float32(1.0)})
            return
        credited = event.credited
        actions = credited.actions if credited.actions is not None else [event.action] * len(credited.labels)
        for image, action, label, weight in zip(credited.observations, actions, credited.labels, credited.weights):
            self.pending.append({**common, "label": np.asarray(label, dtype=np.float32),
                                 "action": np.asarray(action, dtype=np.float32),
                                 "image": np.array(image), "weight": np.float32(weight)})


def _to_saveable(value: Any) -> Any:
    """Numpy arrays as tagged tensors, so that torch.load(weights_only=True) reads them back."""
    if isinstance(value, np.ndarray):
        return {"__ndarray__": torch.from_numpy(np.ascontiguousarray(value).copy())}
    if isinstance(value, dict):
        return {key: _to_saveable(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return type(value)(_to_saveable(item) for item in value)
    return value


def _from_saveable(value: Any) -> Any:
    if isinstance(value, dict):
        if set(value) == {"__ndarray__"}:
            return value["__ndarray__"].numpy()
        return {key: _from_saveable(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return type(value)(_from_saveable(item) for item in value)
    return value


class SessionStore:
    """The folder of one teaching session. Create with `create`, reopen with `open`."""

    def __init__(self, directory: Path, manifest: dict[str, Any], log_chunks: int,
                 log_digests: list[str] | None = None, demonstration_digest: str | None = None,
                 frame_chunks: int = 0, frame_digests: list[str] | None = None):
        self.directory = directory
        self.manifest = manifest
        self.log_chunks = log_chunks
        """Chunks of the corrections log that the last saved state includes."""
        self.log_digests: list[str] = list(log_digests or [])
        """Their SHA-256 digests (hex), for the next state (empty for a state written without them)."""
        self.frame_chunks = frame_chunks
        """Chunks of recorded frames that the last saved state includes (0: none recorded)."""
        self.frame_digests: list[str] = list(frame_digests or [])
        """Their SHA-256 digests (hex)."""
        self.demonstration_digest = demonstration_digest
        """SHA-256 (hex) of the demonstration file the last saved state includes (None: no such file)."""

    @property
    def task(self) -> str:
        return self.manifest["task"]

    @property
    def records_frames(self) -> bool:
        """Whether the session was begun on a world that cannot be rewound, and so records the
        observation of every step (session.json's `records_frames`)."""
        return bool(self.manifest.get("records_frames", False))

    @staticmethod
    def refuse_existing(directory: str | Path) -> None:
        """Raise SessionError if `directory` already holds a session (which must not be overwritten),
        FolderError if it holds a sweep or an evaluation, or cannot be written in (read-only, full)."""
        directory = Path(directory)
        if (directory / MANIFEST_FILE).exists() or (directory / STATE_FILE).exists():
            raise SessionError(f"{directory} already holds a teaching session: continue it with "
                               f"--resume {directory}, or give --session a new folder")
        refuse_kind(directory, "a teaching session", "--session")
        check_writable(directory, "--session")

    @classmethod
    def create(cls, directory: str | Path, task: str, manifest: dict[str, Any]) -> "SessionStore":
        """Start a session folder (made if missing) for `task`; `manifest` holds its seeds and
        settings. A folder that already holds a session is refused, and left unchanged."""
        directory = Path(directory)
        cls.refuse_existing(directory)
        manifest = {"format": SESSION_FORMAT, "version": SESSION_VERSION, "task": task, **manifest}
        try:
            directory.mkdir(parents=True, exist_ok=True)
            (directory / LOG_DIR).mkdir(exist_ok=True)
            write_atomically(directory / MANIFEST_FILE, lambda stream: json.dump(manifest, stream, indent=2))
        except OSError as error:
            raise FolderError(f"--session {directory}: cannot write {MANIFEST_FILE} there: "
                              f"{error.strerror or error}") from None
        return cls(directory, manifest, log_chunks=0)

    @classmethod
    def open(cls, directory: str | Path, task: str | None = None,
             unsaved: bool = False) -> tuple["SessionStore", dict[str, Any] | None]:
        """Reopen a session folder and read its last saved state: (store, state).

        A folder that is missing, corrupt or damaged (the state's archive checksums, each log
        chunk's SHA-256), of another version or (with `task`) of another task raises SessionError
        saying which, and nothing in it is changed. With `unsaved`, a folder stopped before its
        first save (a session.json, no state.pt) gives state None: the session starts afresh.
        """
        directory = Path(directory)
        manifest_path = directory / MANIFEST_FILE
        if not manifest_path.is_file():
            refuse_kind(directory, "a teaching session", "", MANIFEST_FILE)
            raise SessionError(f"{directory} holds no teaching session (no {MANIFEST_FILE}); start one "
                               f"with --session {directory}")
        try:
            manifest = json.loads(manifest_path.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError) as error:
            raise SessionError(f"{manifest_path} is corrupt: {error}") from error
        if not isinstance(manifest, dict) or manifest.get("format") != SESSION_FORMAT:
            raise SessionError(f"{manifest_path} is not a D-COACH session file")
        if manifest.get("version") != SESSION_VERSION:
            raise SessionError(f"{directory} is a session of format version {manifest.get('version')}; "
                               f"this testbed reads version {SESSION_VERSION}")
        for name, kind in MANIFEST_FIELDS.items():
            if not isinstance(manifest.get(name), kind) or isinstance(manifest.get(name), bool):
                raise SessionError(f"{manifest_path} is damaged: its {name!r} is "
                                   f"{'missing' if name not in manifest else repr(manifest[name])}, where a "
                                   f"session file has a {getattr(kind, '__name__', kind)}")
        if task is not None and manifest.get("task") != task:
            raise SessionError(f"{directory} is a session of the {manifest.get('task')!r} task, not {task!r}: "
                               f"resume it with python -m tasks.{manifest.get('task')}")
        state_path = directory / STATE_FILE
        if not state_path.is_file():
            if unsaved:
                return cls(directory, manifest, log_chunks=0), None
            raise SessionError(f"{directory} has no saved state ({STATE_FILE} is missing: it stopped before its "
                               f"first save); --resume {directory} starts it afresh with its own settings")
        payload = read_torch_file(state_path, SessionError, f"{state_path} is corrupt")
        if not isinstance(payload, dict) or payload.get("format") != SESSION_FORMAT \
                or payload.get("task") != manifest["task"] or not isinstance(payload.get("log_chunks"), int):
            raise SessionError(f"{state_path} is not the state of this session")
        digests = payload.get("log_digests")
        if digests is not None and (not isinstance(digests, list) or len(digests) != payload["log_chunks"]):
            raise SessionError(f"{state_path} is not the state of this session (its log digests do not match)")
        demonstration_digest = payload.get("demonstration_digest")
        if demonstration_digest is not None and not isinstance(demonstration_digest, str):
            raise SessionError(f"{state_path} is not the state of this session (its demonstration digest is not one)")
        frame_chunks, frame_digests = payload.get("frame_chunks", 0), payload.get("frame_digests", [])
        if not isinstance(frame_chunks, int) or not isinstance(frame_digests, list) \
                or len(frame_digests) != frame_chunks:
            raise SessionError(f"{state_path} is not the state of this session (its frame digests do not match)")
        store = cls(directory, manifest, log_chunks=payload["log_chunks"], log_digests=digests,
                    demonstration_digest=demonstration_digest, frame_chunks=frame_chunks,
                    frame_digests=frame_digests)
        store._verify_chunks(LOG_DIR, store.log_chunks, digests, "corrections log chunk")
        store._verify_chunks(FRAMES_DIR, frame_chunks, frame_digests, "recorded frames chunk")
        store._verify_demonstration()
        return store, _from_saveable(payload["state"])

    def _verify_chunks(self, folder: str, count: int, digests: list[str] | None, what: str) -> None:
        """Raise SessionError if one of the `count` chunks of the saved log in `folder` is missing or
        damaged: against its SHA-256 in the state (`digests`), or, for a state written without
        them, its archive's checksums."""
        for chunk in range(count):
            path = self._chunk_path(chunk, folder)
            if not path.is_file():
                raise SessionError(f"{self.directory}: {what} {path.name} is missing")
            if digests is not None:
                if hashlib.sha256(path.read_bytes()).hexdigest() != digests[chunk]:
                    raise SessionError(f"{path} is damaged: its contents are not those that were saved "
                                       "(SHA-256 differs)")
            elif (damage := verify_archive(path, "a numpy archive")) is not None:
                raise SessionError(f"{path} is corrupt: {damage}")

    def _verify_demonstration(self) -> None:
        """Raise SessionError if the state names a demonstration file that is missing or whose
        SHA-256 is not the one saved."""
        if self.demonstration_digest is None:
            return
        path = self.directory / DEMONSTRATION_FILE
        if not path.is_file():
            raise SessionError(f"{self.directory}: the demonstration the autoencoder was pre-trained on "
                               f"({DEMONSTRATION_FILE}) is missing")
        if hashlib.sha256(path.read_bytes()).hexdigest() != self.demonstration_digest:
            raise SessionError(f"{path} is damaged: its contents are not those that were saved (SHA-256 differs)")

    def _chunk_path(self, chunk: int, folder: str = LOG_DIR) -> Path:
        return self.directory / folder / f"{chunk:06d}.npz"

    def _write_chunk(self, folder: str, chunk: int, rows: dict[str, np.ndarray], compressed: bool) -> str:
        """Write `rows` as chunk number `chunk` of the log in `folder`; returns its SHA-256 (hex)."""
        stream = io.BytesIO()
        (np.savez_compressed if compressed else np.savez)(stream, **rows)
        data = stream.getvalue()
        (self.directory / folder).mkdir(exist_ok=True)
        write_atomically(self._chunk_path(chunk, folder), lambda out: out.write(data), binary=True)
        return hashlib.sha256(data).hexdigest()

    def save(self, state: dict[str, Any], corrections: dict[str, np.ndarray] | None,
             demonstration: np.ndarray | None = None, frames: dict[str, np.ndarray] | None = None) -> None:
        """Write the corrections made since the last save (`CorrectionLog.take`) as a new chunk of
        the log, the frames of the steps since then (`FrameLog.take`) as a new compressed chunk of
        the recorded frames, and basic D-COACH's `demonstration` images (n, H, W, C) uint8 if the
        folder has none yet, then `state` (the commit point, with every file's SHA-256). The chunk
        counts and the demonstration's digest change only once the state is committed: after a
        failure the files written are not part of the session (the next save writes them again)."""
        chunks, digests = self.log_chunks, list(self.log_digests)
        frame_chunks, frame_digests = self.frame_chunks, list(self.frame_digests)
        demonstration_digest = self.demonstration_digest
        if demonstration is not None and demonstration_digest is None:
            stream = io.BytesIO()
            np.savez(stream, image=np.asarray(demonstration))
            data = stream.getvalue()
            write_atomically(self.directory / DEMONSTRATION_FILE, lambda out: out.write(data), binary=True)
            demonstration_digest = hashlib.sha256(data).hexdigest()
        if corrections is not None:
            digests.append(self._write_chunk(LOG_DIR, chunks, corrections, compressed=False))
            chunks += 1
        if frames is not None:
            frame_digests.append(self._write_chunk(FRAMES_DIR, frame_chunks, frames, compressed=True))
            frame_chunks += 1
        payload = {"format": SESSION_FORMAT, "version": SESSION_VERSION, "task": self.task,
                   "log_chunks": chunks, "log_digests": digests, "demonstration_digest": demonstration_digest,
                   "frame_chunks": frame_chunks, "frame_digests": frame_digests, "state": _to_saveable(state)}
        # serialised first: torch reports a failed write (a full disk) as an obscure RuntimeError
        state_bytes = torch_bytes(payload)
        write_atomically(self.directory / STATE_FILE, lambda stream: stream.write(state_bytes), binary=True)
        self.log_chunks, self.log_digests = chunks, digests
        self.frame_chunks, self.frame_digests = frame_chunks, frame_digests
        self.demonstration_digest = demonstration_digest

    def demonstration(self) -> np.ndarray | None:
        """The demonstration's images (n, H, W, C) uint8 the saved state's autoencoder was
        pre-trained on, or None if the saved state names none (checked against its SHA-256 on open)."""
        if self.demonstration_digest is None:
            return None
        path = self.directory / DEMONSTRATION_FILE
        try:
            with np.load(path, allow_pickle=False) as data:
                return data["image"]
        except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as error:
            reason = ("it holds pickled objects, not the plain arrays a session writes"
                      if "allow_pickle" in str(error) else f"{type(error).__name__}: {error}")
            raise SessionError(f"{path} is corrupt: {reason}") from None

    def _read_chunks(self, folder: str, count: int) -> list[dict[str, np.ndarray]]:
        """The `count` chunks of the saved log in `folder`, oldest first."""
        chunks = []
        for chunk in range(count):
            path = self._chunk_path(chunk, folder)
            try:
                with np.load(path, allow_pickle=False) as data:
                    chunks.append({name: data[name] for name in data.files})
            except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as error:
                # numpy's own message for a pickled array suggests loading it with pickles allowed:
                # wrong for a file that should hold plain arrays only
                reason = ("it holds pickled objects, not the plain arrays a session writes"
                          if "allow_pickle" in str(error) else f"{type(error).__name__}: {error}")
                raise SessionError(f"{path} is corrupt: {reason}") from None
        return chunks

    def corrections(self) -> dict[str, np.ndarray]:
        """The whole corrections log of the saved state, oldest first: step, agent_step, time,
        weight (n,), h, label, action (n, A), image (n, H, W, C)."""
        chunks = self._read_chunks(LOG_DIR, self.log_chunks)
        if not chunks:
            return {}
        for chunk in chunks:  # logs written before corrections had weights: every row weighs 1
            chunk.setdefault("weight", np.ones(len(chunk["label"]), dtype=np.float32))
        return {name: np.concatenate([chunk[name] for chunk in chunks]) for name in chunks[0]}

    def frames(self) -> dict[str, np.ndarray]:
        """The recorded frames of the saved state, one row a step in step order: observation
        (N, *obs_shape) as the policy saw it, and state (N, D) float32 beside an image where the
        env reports one; empty if the session recorded none."""
        chunks = self._read_chunks(FRAMES_DIR, self.frame_chunks)
        if not chunks:
            return {}
        return {name: np.concatenate([chunk[name] for chunk in chunks]) for name in chunks[0]}
