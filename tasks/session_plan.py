"""A teaching session's request checked in one place before anything starts (`plan_request`; from
a command line, `plan_session`): its settings resolved or resumed, its teacher, keyboard, device,
recording and folders, each refused with a message that says what is wrong and what is allowed."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from dcoach.arm.calibration import Calibration
from dcoach.errors import ConfigError, DCoachError
from dcoach.folders import check_writable, refuse_kind
from dcoach.policy_teacher import TeacherSource, checkpoint_digest, load_teacher_policy
from dcoach.registry import TaskSpec
from dcoach.session import SessionStore
from dcoach.session.contract import scene_of
from dcoach.session.keys import KeyMap
from dcoach.session.outputs import COSTS_FILE, POLICY_FILE, REWARDS_FILE, SUMMARY_FILE
from dcoach.session.settings import SessionSettings, resolve_settings
from dcoach.viz import RerunTarget, display_set, parse_rerun_target
from tasks.resume_rules import check_teacher_policy, refuse_finished, settings_for_resume
from tasks.session_request import DeviceSettings, SessionRequest
from tasks.teaching_command_line import read_command_line, teaching_usage_error
from tasks.teaching_options import option_flag


FREEZING_OPTIONS = ("AgentConfig.ae_threshold", "AgentConfig.ae_check_interval")
"""The settings of the encoder's freezing rule: they act on a variant that freezes (A) only."""
AUTOENCODER_OPTIONS = ("AgentConfig.ae_learning_rate", "AgentConfig.ae_window")
"""The settings of the autoencoder's training and of its error's running mean (the freezing rule's,
and the reported error): they act on a variant that has one (A, B, basic)."""


def refuse_idle_options(spec: TaskSpec, settings: SessionSettings, given: Sequence[str]) -> None:
    """Raise ConfigError if a setting the user gave (`given`, keys) acts on a part of the method the
    session's variant does not have: its freezing rule, or its autoencoder."""
    variant = settings.agent.spec
    autoencoder = variant.uses_autoencoder or variant.demonstrates
    idle = [key for key in given if (key in FREEZING_OPTIONS and not variant.freezes)
            or (key in AUTOENCODER_OPTIONS and not autoencoder)]
    if idle:
        what = "has no autoencoder" if not autoencoder else "has no freezing rule"
        chosen = settings.sources.get("AgentConfig.variant")
        sources = {"user": "--variant", "preset": f"the {settings.preset} preset's",
                   "scene": f"the {settings.preset} preset's on --scene {settings.env.scene}"}
        source = sources.get(chosen.layer if chosen is not None else "user",
                             f"the {settings.preset} preset's default on the {spec.name}")
        raise ConfigError(f"{', '.join(option_flag(spec, key) for key in idle)}: variant {settings.agent.variant} "
                          f"({source}) {what}, so it would change nothing: drop it, or teach a variant that has "
                          "it (--variant A)")


@dataclass(frozen=True)
class SessionPlan:
    """A teaching session's request, checked: what `tasks.build.build_session` makes a session of."""

    spec: TaskSpec
    request: SessionRequest
    settings: SessionSettings
    resumed: SessionStore | None
    """The session folder of --resume, opened (None for a new session)."""
    saved_state: dict | None
    """Its saved state, to continue from."""
    rerun: RerunTarget | None
    backend: Callable | None
    """The backend factory of --backend real (None: the simulation)."""
    key_map: KeyMap | None
    """--teacher keyboard's key map."""
    teacher: TeacherSource = TeacherSource("sim")
    """Who teaches (--teacher)."""

    @property
    def outs(self) -> list[Path]:
        """The folders that get the output files: --out, and the session folder."""
        folder = self.request.session if self.resumed is None else self.resumed.directory
        return [path for path in (self.request.out, folder) if path is not None]


def plan_request(spec: TaskSpec, request: SessionRequest) -> SessionPlan:
    """Check a session's request, applying the resume rules: DCoachError names what is wrong and
    what is allowed, before anything is created or changed."""
    store, saved_state = None, None
    teacher = TeacherSource.parse(request.teacher, spec.teachers, spec.shipped_teacher)
    if request.resume is not None:
        store, saved_state = SessionStore.open(request.resume, task=spec.name, unsaved=True)
        check_writable(store.directory, "--resume", "a session continues in its own folder: copy it to a "
                       "writable place and resume the copy")
        settings = settings_for_resume(spec, request.user, store.manifest)
        check_teacher_policy(settings.teacher_policy, teacher)
        refuse_finished(store.directory, saved_state, settings.session)
    elif request.settings is not None:  # a sweep's job: its options are the sweep's, for all its variants
        settings = request.settings
    else:
        settings = resolve_settings(spec, request.user)
        refuse_idle_options(spec, settings, list(request.user.values))
    if store is None and teacher.kind == "policy":
        load_teacher_policy(teacher.path, spec.name)  # a bad checkpoint is refused before anything is made
        settings = dataclasses.replace(settings, teacher_policy={
            "path": str(teacher.path), "sha256": checkpoint_digest(teacher.path)})
    settings.check()
    settings.agent.spec.check_teacher(teacher.kind)
    if settings.teacher.absolute and not teacher.simulated:
        raise ConfigError(f"--teacher-absolute makes the simulated teacher give its actions; --teacher {request.teacher} "
                          "gives relative corrections with keys: drop --teacher-absolute, or teach with --teacher sim")
    recording, device = request.recording, request.device
    rerun = parse_rerun_target(recording.rerun, recording.rerun_bind) if recording.rerun is not None else None
    if recording.rerun_frame_every < 1:
        raise ConfigError(f"--rerun-frame-every must be >= 1 step, got {recording.rerun_frame_every}")
    key_map = None
    if teacher.kind == "keyboard":
        if request.keyboard == "window" and not display_set():  # else the session runs, then fails at its end
            raise ConfigError("--keyboard window needs a display and none is set (DISPLAY and WAYLAND_DISPLAY are "
                              "empty): use --keyboard terminal, or set DISPLAY")
        key_map = (KeyMap.from_file(request.key_map) if request.key_map is not None
                   else KeyMap.from_file(spec.key_map) if spec.key_map is not None else KeyMap.arrows())
    elif request.key_map is not None:  # else it would be ignored without a word
        raise ConfigError(f"--key-map sets the keys of --teacher keyboard; this session's teacher is "
                          f"{request.teacher}: drop --key-map, or teach with --teacher keyboard")
    real_only = [flag for flag, value in (("--port", device.port), ("--camera", device.camera),
                                          ("--bus-retries", device.bus_retries)) if value is not None]
    if device.backend != "real" and real_only:  # else they would be ignored without a word
        raise ConfigError(f"{', '.join(real_only)} set the real arm's devices; this session runs in simulation "
                          f"(--backend {device.backend}): drop them, or add --backend real")
    if device.backend == "real" and scene_of(settings.env) != "plain":
        raise ConfigError(f"--scene {settings.env.scene} exists in simulation only: a real arm's scene is what "
                          "its camera sees; use --scene plain (the default) with --backend real")
    backend = real_backend(device) if device.backend == "real" else None
    if request.session is not None:
        SessionStore.refuse_existing(request.session)
    if request.out is not None and not request.force:
        refuse_used_out(request.out, store.directory if store is not None else request.session)
    if request.out is not None:
        refuse_kind(request.out, "a folder for a session's files", "--out")
        check_writable(request.out, "--out")
    return SessionPlan(spec=spec, request=request, settings=settings, resumed=store, saved_state=saved_state,
                       rerun=rerun, backend=backend, key_map=key_map, teacher=teacher)


def plan_session(spec: TaskSpec, argv: Sequence[str] | None) -> SessionPlan:
    """Read and check a teaching command line (`read_command_line`, `plan_request`); bad options and
    a session folder that cannot be used exit with status 2 and a message naming what is wrong and
    what is allowed, before anything is created or changed."""
    request = read_command_line(spec, argv)
    try:
        return plan_request(spec, request)
    except DCoachError as error:
        teaching_usage_error(spec, str(error))


RUN_FILES = (SUMMARY_FILE, COSTS_FILE, REWARDS_FILE, POLICY_FILE)
"""What a session writes to --out: a folder holding any of them holds an earlier run."""


def refuse_used_out(out: Path, session_folder: Path | None = None) -> None:
    """Raise ConfigError if --out `out` holds an earlier run's files (a session's own folder, which
    it rewrites as it goes, is not an earlier run)."""
    if session_folder is not None and out.resolve() == Path(session_folder).resolve():
        return
    found = [name for name in RUN_FILES if (out / name).exists()]
    if found:
        raise ConfigError(f"--out {out} already holds an earlier run ({', '.join(found)}): give --out a new "
                          "folder, or add --force to overwrite it")


def arm_calibration(device: DeviceSettings) -> Calibration:
    """The real arm's calibration: --calibration's file, with --bus-retries over its retries."""
    calibration = Calibration.load(device.calibration)
    if device.bus_retries is not None:
        calibration = dataclasses.replace(calibration, retries=device.bus_retries)
    return calibration


def real_backend(device: DeviceSettings) -> Callable:
    """The backend factory of --backend real (the calibration is read now, the devices opened
    when the env is made)."""
    from dcoach.arm.real import RealBackend
    if device.camera is None:
        raise ConfigError("--backend real needs --camera SOURCE (a device index, a device path, a video file "
                          "or a stream URL; python -m tasks.emulate prints one)")
    calibration = arm_calibration(device)
    return lambda scene, ee_height: RealBackend(scene, calibration, ee_height, device.camera, device.port)
