"""A teaching session's folder: its settings, its saved state, and the log of every correction.

    DIR/session.json        what the session is: task, seeds, settings (written once)
    DIR/state.pt            the whole teaching state at the last save (replaced atomically)
    DIR/corrections/N.npz   the corrections log, one chunk per save that had new corrections
    DIR/summary.json, costs.csv, policy.pt   the --out files, kept current

state.pt is the commit point: it names how many log chunks belong to it, so a chunk written
by a save that was killed before its state.pt landed is ignored (and rewritten by the next save).
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from dcoach.atomic_files import write_atomically
from dcoach.checkpoint import read_torch_file
from dcoach.errors import SessionError
from dcoach.session.loop import StepEvent

SESSION_FORMAT = "dcoach-session"
SESSION_VERSION = 1
MANIFEST_FILE = "session.json"
STATE_FILE = "state.pt"
LOG_DIR = "corrections"


@dataclass
class CorrectionLog:
    """Every correction of a session, kept in memory until the next save writes it out.

    An observer of the session's steps: on each corrected step it keeps the agent step, the
    session time, h, the label, the action and the image it was given on, and weight 1. A
    credited correction (credit assignment) is one row per step it was given to, each with that
    step's image, action, label and weight, and the agent step and time of the correction.
    """

    pending: list[dict[str, Any]] = field(default_factory=list)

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

    def take(self) -> dict[str, np.ndarray] | None:
        """The pending corrections as arrays (one row each), or None if there are none; they are
        no longer pending after this (`give_back` returns them if their save failed)."""
        if not self.pending:
            return None
        taken = {name: np.stack([entry[name] for entry in self.pending]) for name in self.pending[0]}
        self.pending = []
        return taken

    def give_back(self, corrections: dict[str, np.ndarray] | None) -> None:
        """Put corrections taken for a save that failed back in front of the pending ones."""
        if corrections is None:
            return
        names = list(corrections)
        rows = [{name: corrections[name][i] for name in names} for i in range(len(corrections[names[0]]))]
        self.pending = rows + self.pending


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

    def __init__(self, directory: Path, manifest: dict[str, Any], log_chunks: int):
        self.directory = directory
        self.manifest = manifest
        self.log_chunks = log_chunks
        """Chunks of the corrections log that the last saved state includes."""

    @property
    def task(self) -> str:
        return self.manifest["task"]

    @staticmethod
    def refuse_existing(directory: str | Path) -> None:
        """Raise SessionError if `directory` already holds a session (which must not be overwritten)."""
        directory = Path(directory)
        if (directory / MANIFEST_FILE).exists() or (directory / STATE_FILE).exists():
            raise SessionError(f"{directory} already holds a teaching session: continue it with "
                               f"--resume {directory}, or give --session a new folder")

    @classmethod
    def create(cls, directory: str | Path, task: str, manifest: dict[str, Any]) -> "SessionStore":
        """Start a session folder (made if missing) for `task`; `manifest` holds its seeds and
        settings. A folder that already holds a session is refused, and left unchanged."""
        directory = Path(directory)
        cls.refuse_existing(directory)
        directory.mkdir(parents=True, exist_ok=True)
        (directory / LOG_DIR).mkdir(exist_ok=True)
        manifest = {"format": SESSION_FORMAT, "version": SESSION_VERSION, "task": task, **manifest}
        write_atomically(directory / MANIFEST_FILE, lambda stream: json.dump(manifest, stream, indent=2))
        return cls(directory, manifest, log_chunks=0)

    @classmethod
    def open(cls, directory: str | Path, task: str | None = None) -> tuple["SessionStore", dict[str, Any]]:
        """Reopen a session folder and read its last saved state: (store, state).

        A folder that is missing, corrupt, of another version or (with `task`) of another task
        raises SessionError saying which, and nothing in it is changed.
        """
        directory = Path(directory)
        manifest_path = directory / MANIFEST_FILE
        if not manifest_path.is_file():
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
        if task is not None and manifest.get("task") != task:
            raise SessionError(f"{directory} is a session of the {manifest.get('task')!r} task, not {task!r}: "
                               f"resume it with python -m tasks.{manifest.get('task')}")
        state_path = directory / STATE_FILE
        if not state_path.is_file():
            raise SessionError(f"{directory} has no saved state ({STATE_FILE} is missing)")
        payload = read_torch_file(state_path, SessionError, f"{state_path} is corrupt")
        if not isinstance(payload, dict) or payload.get("format") != SESSION_FORMAT \
                or payload.get("task") != manifest["task"]:
            raise SessionError(f"{state_path} is not the state of this session")
        store = cls(directory, manifest, log_chunks=payload["log_chunks"])
        for chunk in range(store.log_chunks):
            if not store._chunk_path(chunk).is_file():
                raise SessionError(f"{directory}: corrections log chunk {store._chunk_path(chunk).name} is missing")
        return store, _from_saveable(payload["state"])

    def _chunk_path(self, chunk: int) -> Path:
        return self.directory / LOG_DIR / f"{chunk:06d}.npz"

    def save(self, state: dict[str, Any], corrections: dict[str, np.ndarray] | None) -> None:
        """Write the corrections made since the last save (`CorrectionLog.take`) as a new chunk of
        the log, then `state` (the commit point)."""
        chunks = self.log_chunks
        if corrections is not None:
            write_atomically(self._chunk_path(chunks), lambda stream: np.savez(stream, **corrections), binary=True)
            chunks += 1
        payload = {"format": SESSION_FORMAT, "version": SESSION_VERSION, "task": self.task,
                   "log_chunks": chunks, "state": _to_saveable(state)}
        write_atomically(self.directory / STATE_FILE, lambda stream: torch.save(payload, stream), binary=True)
        self.log_chunks = chunks

    def corrections(self) -> dict[str, np.ndarray]:
        """The whole corrections log of the saved state, oldest first: step, agent_step, time,
        weight (n,), h, label, action (n, A), image (n, H, W, C)."""
        chunks = []
        for chunk in range(self.log_chunks):
            try:
                with np.load(self._chunk_path(chunk), allow_pickle=False) as data:
                    chunks.append({name: data[name] for name in data.files})
            except (OSError, ValueError, zipfile.BadZipFile) as error:
                raise SessionError(f"{self._chunk_path(chunk)} is corrupt: {error}") from error
        if not chunks:
            return {}
        for chunk in chunks:  # logs written before corrections had weights: every row weighs 1
            chunk.setdefault("weight", np.ones(len(chunk["label"]), dtype=np.float32))
        return {name: np.concatenate([chunk[name] for chunk in chunks]) for name in chunks[0]}
