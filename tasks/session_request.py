"""What a teaching session is asked for, whoever asks (a command line, a batch's job, a benchmark):
the user layer of its settings, who teaches, its folders, its device and its recording."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dcoach.registry import TaskSpec
from dcoach.session.settings import SessionSettings, UserLayer, setting_keys
from dcoach.viz import LOOPBACK
from tasks.teaching_options import teaching_options


@dataclass(frozen=True)
class DeviceSettings:
    """Where a session runs: the simulation, or the real arm's devices (--backend real)."""

    backend: str = "sim"
    port: str | None = None
    camera: str | None = None
    calibration: Path | None = None
    bus_retries: int | None = None


@dataclass(frozen=True)
class RecordingSettings:
    """What rerun records of a session (--rerun)."""

    rerun: str | None = None
    rerun_bind: str = LOOPBACK
    rerun_frame_every: int = 10


@dataclass(frozen=True)
class SessionRequest:
    """What a teaching session is asked for, whoever asks (a command line, a batch's job): the user
    layer of its settings, who teaches, where its files go, its device and its recording."""

    user: UserLayer = UserLayer()
    teacher: str = "sim"
    """--teacher: sim, keyboard or policy[:PATH]."""
    out: Path | None = None
    force: bool = False
    session: Path | None = None
    resume: Path | None = None
    keyboard: str = "auto"
    key_map: Path | None = None
    device: DeviceSettings = DeviceSettings()
    recording: RecordingSettings = RecordingSettings()
    settings: SessionSettings | None = None
    """Settings resolved already (a batch's job is handed them): `user` is not read then."""


def request_from_options(spec: TaskSpec, given: Mapping[str, Any]) -> SessionRequest:
    """The request of the options a command line gave (destination -> value; the others are
    absent): the settings' keys become the user layer."""
    keys = set(setting_keys(spec))
    own = {option.dest: given.get(option.dest, option.default) for option in teaching_options(spec)
           if option.dest not in keys}
    device = DeviceSettings(**{name: own[name] for name in ("backend", "port", "camera", "calibration", "bus_retries")
                               if name in own})
    return SessionRequest(
        user=UserLayer({key: value for key, value in given.items() if key in keys}, given.get("preset"),
                       given.get("teacher_preset")),
        teacher=own["teacher"], out=own["out"], force=own["force"], session=own["session"], resume=own["resume"],
        keyboard=own["keyboard"], key_map=own["key_map"], device=device,
        recording=RecordingSettings(own["rerun"], own["rerun_bind"], own["rerun_frame_every"]))
