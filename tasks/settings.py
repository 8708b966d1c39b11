"""A teaching command's settings: its options (`teaching_options`, generated from the session's
dataclasses), the command line as one producer of a session's request (`read_command_line`), and
the request checked in one place before anything starts (`plan_request`, `plan_session`)."""

from __future__ import annotations

import argparse
import dataclasses
import typing
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dcoach.agent import AgentConfig
from dcoach.arm.calibration import EXAMPLE_CALIBRATION, Calibration
from dcoach.arm.clutter import SCENES
from dcoach.arm.env import OBSERVATIONS
from dcoach.coach import CoachConfig
from dcoach.errors import ConfigError, DCoachError, OptionError, SessionError
from dcoach.networks import ENCODER_OUTPUTS, NetworkConfig
from dcoach.session import SessionConfig, SessionStore
from dcoach.session.cli_config import CommandOption, CommandParser, config_options, folder_path, given_path, integer_in
from dcoach.session.outputs import COSTS_FILE, POLICY_FILE, REWARDS_FILE, SUMMARY_FILE, steps_file
from dcoach.session.keys import KeyMap
from dcoach.session.settings import (DEFAULT_TEACHER_PRESET, SessionSettings, UserLayer, layered_settings,
                                     resolve_settings, setting_keys, settings_differences)
from dcoach.registry import TaskSpec
from dcoach.registry.preset_tables import DEFAULT_PRESET, PRESETS
from dcoach.folders import check_writable, refuse_kind
from dcoach.variants import variant_names
from dcoach.policy_teacher import PREFIX, TeacherSource, checkpoint_digest, load_teacher_policy
from dcoach.policy_teacher import usage as teacher_kind_usage
from dcoach.teachers import TEACHER_PRESETS, TeacherConfig
from dcoach.viz import KEYBOARD_MODES, LOOPBACK, RERUN_TARGETS, RerunTarget, display_set, parse_rerun_target

RESUMABLE_OPTIONS = ("SessionConfig.minutes", "SessionConfig.progress_seconds", "SessionConfig.save_seconds",
                     "SessionConfig.torch_threads", "SessionConfig.quiet", "SessionConfig.final_seconds",
                     "SessionConfig.success_seconds")
"""Settings that a resumed session may change (the others are the session's own, kept from its start)."""


FULL_HELP = {
    "--teacher": "Who corrects the policy: sim (the simulated teacher), keyboard (you, in real time), or, where the "
                 "task has it, policy:PATH (the simulated teacher with an image policy's checkpoint as its expert); "
                 "policy alone: the image policy the task ships (the paper's teacher).",
    "--session": "Keep the whole teaching state in DIR (saved throughout; --resume DIR continues it).",
    "--resume": "Continue the session kept in DIR up to --minutes of teacher time in all.",
    "--preset": "The settings' defaults: this testbed's (tuned) or the paper's (docs/presets.md).",
    "--teacher-preset": "--teacher sim: ideal (the paper's) or human (a delay, one key at a time, bursts, "
                        "mistakes: docs/teaching.md).",
    "--keyboard": "--teacher keyboard: a window, the terminal, or auto (a window if one opens).",
    "--key-map": "--teacher keyboard: a TOML key map or the name of a shipped one, e.g. diagonals (default: the "
                 "task's own map, or the arrow keys in image axes).",
    "--rerun": "Record with rerun: save:PATH.rrd, spawn a viewer, or serve a web viewer.",
    "--rerun-bind": "--rerun serve: the address to listen on; another than 127.0.0.1 opens the viewer and the "
                    "camera images to the network, unauthenticated.",
    "--rerun-frame-every": "Log the full camera frame and the reconstruction every STEPS steps.",
    "--backend": "sim: the MuJoCo simulation; real: servos on --port, the camera --camera.",
    "--camera": "The overhead camera: a device index, a device path, a video file or a stream URL.",
    "--calibration": "The arm's calibration, TOML (default: the example, which matches the emulator).",
}
"""The long help of options whose --help line is short (docs/options.md shows these)."""


def teaching_options(spec: TaskSpec) -> list[CommandOption]:
    """Every option of the task's teaching command, in --help's order, grouped by what they set:
    one per setting of the session's dataclasses, and the command's own (who teaches, folders,
    device, recording)."""
    teacher_help = "who corrects: sim, keyboard (you)" + (" or an image policy" if "policy" in spec.teachers else "")
    options = [
        CommandOption(("--teacher",), "teacher", "session", None, {"metavar": teacher_usage(spec), "help": teacher_help}),
        CommandOption(("--out",), "out", "session", None, {"type": folder_path, "metavar": "DIR", "help":
                      f"write summary.json, {steps_file(spec.metric)} and policy.pt to DIR"}),
        CommandOption(("--force",), "force", "session", False, {"action": "store_true", "help":
                      "let --out overwrite an earlier run's files in DIR"}),
        CommandOption(("--session",), "session", "session", None, {"type": folder_path, "metavar": "DIR", "help":
                      "keep the whole teaching state in DIR, resumable"}, exclusive="folder"),
        CommandOption(("--resume",), "resume", "session", None, {"type": given_path, "metavar": "DIR", "help":
                      "continue the session kept in DIR up to --minutes"}, exclusive="folder"),
        CommandOption(("--preset",), "preset", "session", DEFAULT_PRESET, {"choices": PRESETS, "help":
                      "the defaults: this testbed's or the paper's (default: %(default)s)"}),
        *config_options(SessionConfig, "session"),
        *config_options(AgentConfig, "agent", choices={"variant": variant_names()}),
        *config_options(NetworkConfig, "agent", choices={"encoder_output": ENCODER_OUTPUTS}),
        *config_options(CoachConfig, "agent"),
        CommandOption(("--teacher-preset",), "teacher_preset", "teacher", DEFAULT_TEACHER_PRESET,
                      {"choices": tuple(TEACHER_PRESETS), "help":
                       "--teacher sim: ideal (the paper's) or human (default: %(default)s)"}),
        *config_options(TeacherConfig, "teacher"),
        CommandOption(("--keyboard",), "keyboard", "teacher", "auto", {"choices": KEYBOARD_MODES, "help":
                      "--teacher keyboard: window, terminal or auto (default: auto)"}),
        CommandOption(("--key-map",), "key_map", "teacher", None, {"type": Path, "metavar": "FILE", "help":
                      f"keyboard keys: a TOML file or shipped map (default: {spec.key_map or 'arrows'})"}),
        *config_options(spec.env_config, "environment", choices={"obs": OBSERVATIONS, "scene": SCENES}),
        *config_options(spec.task_config, f"task ({spec.name})"),
        *(device_options(spec) if "real" in spec.backends else []),
        CommandOption(("--rerun",), "rerun", "recording", None, {"metavar": "|".join(RERUN_TARGETS), "help":
                      "record with rerun: save to a file, spawn or serve a viewer"}),
        CommandOption(("--rerun-bind",), "rerun_bind", "recording", LOOPBACK, {"metavar": "ADDRESS", "help":
                      "--rerun serve: the address to listen on (default: %(default)s)"}),
        CommandOption(("--rerun-frame-every",), "rerun_frame_every", "recording", 10, {"type": int, "metavar": "STEPS",
                      "help": "steps between full frames in the recording (default: 10)"}),
    ]
    # docs/options.md has these in full (tasks.options)
    return [dataclasses.replace(o, full_help=FULL_HELP[o.flags[0]]) if o.flags[0] in FULL_HELP else o for o in options]


def device_options(spec: TaskSpec) -> list[CommandOption]:
    """--backend and the real arm's devices, for a task that runs on one."""
    group = "device (--backend real)"
    return [
        CommandOption(("--backend",), "backend", group, "sim", {"choices": spec.backends, "help":
                      "sim (MuJoCo) or real (servos and a camera) (default: sim)"}),
        CommandOption(("--port",), "port", group, None, {"help":
                      "the servo bus, e.g. /dev/ttyUSB0 (default: the calibration's)"}),
        CommandOption(("--camera",), "camera", group, None, {"metavar": "SOURCE", "help":
                      "the overhead camera: device index or path, video file, URL"}),
        CommandOption(("--calibration",), "calibration", group, EXAMPLE_CALIBRATION, {"type": Path, "metavar": "FILE",
                      "help": "the arm's calibration, TOML (default: the emulator's example)"}),
        CommandOption(("--bus-retries",), "bus_retries", group, None, {"type": integer_in(0), "metavar": "N", "help":
                      "retries of a failed servo exchange (default: the calibration's)"})]


def teacher_usage(spec: TaskSpec) -> str:
    """'sim|keyboard|policy:PATH' (policy[:PATH] where the task ships one): its --teacher values."""
    return "|".join(teacher_kind_usage(kind, spec.shipped_teacher) for kind in spec.teachers)


class TeachingParser(CommandParser):
    """The parser of a teaching command line: it refuses a line by raising OptionError, and its
    --help waits for the whole line (`help_asked`), so that the help shows the defaults of the
    line's --preset, --teacher-preset and --scene wherever they stand."""

    help_asked: argparse.Namespace | None = None
    """The namespace being filled when --help was given (None: it was not)."""


class AskHelp(argparse.Action):
    """--help that notes it was asked (the caller shows the help once the line is read)."""

    def __init__(self, option_strings: list[str], dest: str, help: str | None = None):
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, help=help)

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        setattr(namespace, self.dest, True)
        if isinstance(parser, TeachingParser):
            parser.help_asked = namespace


def build_parser(spec: TaskSpec, defaults: Mapping[str, Any] | None = None) -> TeachingParser:
    """The task's teaching command line (`teaching_options`). Without `defaults` it reads a line:
    its namespace holds only the options given (the user layer) and it raises OptionError for a
    line it refuses; with `defaults` (destination -> value: `shown_defaults`) the options have
    those defaults, for --help and the docs."""
    guides = ["Teaching by hand, sessions and resuming: docs/teaching.md"]
    if spec.guide is not None:
        guides.append(f"this task: {spec.guide}")
    if "real" in spec.backends:
        guides.append("the real arm and its emulator: docs/real-arm.md")
    parser = TeachingParser(
        prog=f"python -m tasks.{spec.name}", short_usage=f"--teacher {teacher_usage(spec)} [options]",
        description=f"Teach the {spec.name} an image-based policy with Enhanced D-COACH.",
        epilog=f"Every option in full: docs/options.md. {'; '.join(guides)}.", add_help=False,
        raise_errors=defaults is None)
    parser.add_argument("-h", "--help", action=AskHelp if defaults is None else "help",
                        help="show this help message and exit")
    groups: dict[str, Any] = {}
    exclusive: dict[str, Any] = {}
    for option in teaching_options(spec):
        if option.group not in groups:
            groups[option.group] = parser.add_argument_group(option.group)
        target = groups[option.group]
        if option.exclusive is not None:
            if option.exclusive not in exclusive:
                exclusive[option.exclusive] = target.add_mutually_exclusive_group()
            target = exclusive[option.exclusive]
        if defaults is None:
            option.add_to(target)
        else:
            option.add_to(target, defaults.get(option.dest, option.default))
    return parser


def shown_defaults(spec: TaskSpec, user: UserLayer = UserLayer()) -> dict[str, Any]:
    """Every option's default (destination -> value) under the layers `user` chooses (its preset,
    teacher preset and scene), without `user`'s own values: what --help and docs/options.md show."""
    defaults: dict[str, Any] = {option.dest: option.default for option in teaching_options(spec)}
    scene = f"{spec.env_config.__name__}.scene"
    chooser = UserLayer({scene: user.values[scene]} if scene in user.values else {}, user.preset, user.teacher_preset)
    defaults.update({key: setting.value for key, setting in layered_settings(spec, chooser).items()
                     if setting.layer != "user"})
    return defaults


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


def read_options(spec: TaskSpec, argv: Sequence[str] | None) -> dict[str, Any]:
    """The options a teaching command line gives (destination -> value); OptionError for a line
    the parser refuses. --help prints the help with the defaults the line chooses, and exits."""
    parser = build_parser(spec)
    try:
        given = vars(parser.parse_args(argv))
    except OptionError:
        if parser.help_asked is None:
            raise
        given = vars(parser.help_asked)  # as argparse does: the help, whatever else the line holds
    if given.pop("help", False):
        user = request_from_options(spec, given).user
        build_parser(spec, shown_defaults(spec, user)).print_help()
        parser.exit(0)
    return given


def teaching_usage_error(spec: TaskSpec, message: str) -> typing.NoReturn:
    """Exit with status 2, the command's usage line and `message`."""
    CommandParser(prog=f"python -m tasks.{spec.name}",
                  short_usage=f"--teacher {teacher_usage(spec)} [options]").usage_error(message)


def read_command_line(spec: TaskSpec, argv: Sequence[str] | None) -> SessionRequest:
    """The request of a teaching command line; a line it refuses exits with status 2 and one line."""
    try:
        given = read_options(spec, argv)
    except OptionError as error:
        teaching_usage_error(spec, str(error))
    if "teacher" not in given:
        teaching_usage_error(spec, "the following arguments are required: --teacher")
    return request_from_options(spec, given)


def option_flag(spec: TaskSpec, key: str) -> str:
    """The command-line flag of a setting's key ('AgentConfig.replay_interval' -> '--replay-interval')."""
    return next(option.flags[0] for option in teaching_options(spec) if option.dest == key)


def settings_for_resume(spec: TaskSpec, user: UserLayer, manifest: dict[str, Any]) -> SessionSettings:
    """The saved session's record, with the settings a resume may change taken from `user`. A
    setting given that would change the session's own raises ConfigError naming each that does."""
    session = resolve_settings(spec, UserLayer({k: v for k, v in user.values.items()
                                                if k.startswith("SessionConfig.")})).session
    try:
        settings = SessionSettings.from_manifest(spec, manifest, session)
    except (KeyError, TypeError, ConfigError) as error:
        raise SessionError(f"the session's settings cannot be read by this version: {error}") from error
    if user.teacher_preset is not None and resolve_settings(spec, user).teacher != settings.teacher:
        raise ConfigError(f"--teacher-preset {user.teacher_preset} differs from the session's teacher: a resumed "
                          "session keeps its settings")
    if user.preset is not None and user.preset != settings.preset:
        raise ConfigError(f"--preset {user.preset} differs from the session's {settings.preset}: a resumed session "
                          "keeps its settings")
    differing = settings_differences(settings, user.values, keep=RESUMABLE_OPTIONS)
    if differing:
        said = "; ".join(f"{option_flag(spec, key)} {user.values[key]} differs from the session's "
                         f"{settings.value(key)}" for key in sorted(differing))
        raise ConfigError(f"{said}: a resumed session keeps its settings (it may change only "
                          f"{', '.join(option_flag(spec, key) for key in RESUMABLE_OPTIONS)})")
    return settings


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
    else:
        settings = request.settings if request.settings is not None else resolve_settings(spec, request.user)
        if teacher.kind == "policy":
            load_teacher_policy(teacher.path, spec.name)  # a bad checkpoint is refused before anything is made
            settings = dataclasses.replace(settings, teacher_policy={
                "path": str(teacher.path), "sha256": checkpoint_digest(teacher.path)})
    settings.check()
    settings.agent.spec.check_teacher(teacher.kind)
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
    if device.backend == "real" and settings.env_value("scene", "plain") != "plain":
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


def refuse_finished(directory: Path, saved_state: dict | None, config: SessionConfig) -> None:
    """Raise ConfigError if the saved session has `config.minutes` of teacher time already: resuming
    it would run no step."""
    times = (saved_state or {}).get("record", {}).get("time") or []
    if not times:
        return
    period = times[0]  # the end of the first step
    if len(times) >= max(1, round(config.seconds / period)):
        raise ConfigError(f"{directory} holds {times[-1] / 60:.2f} minutes of teacher time already and --minutes "
                          f"{config.minutes:g} asks for no more: nothing to do; give --minutes above "
                          f"{times[-1] / 60:.2f} to continue it")


def check_teacher_policy(saved: dict[str, str] | None, teacher: TeacherSource) -> None:
    """A resumed session's teacher policy must be the one it was taught by (ConfigError otherwise)."""
    if saved is None:
        if teacher.kind == "policy":
            raise ConfigError("this session was not taught by a policy: resume it with --teacher sim or keyboard")
        return
    if teacher.kind != "policy":
        raise ConfigError(f"this session was taught by the policy {saved['path']}: resume it with "
                          f"--teacher {PREFIX}{saved['path']}")
    if not teacher.path.is_file() or checkpoint_digest(teacher.path) != saved["sha256"]:
        raise ConfigError(f"--teacher {PREFIX}{teacher.path} is not the checkpoint this session was taught by "
                          f"({saved['path']}, SHA-256 {saved['sha256'][:12]}...)")


def option_names(spec: TaskSpec) -> list[str]:
    """The options a teaching session of `spec` takes, without their dashes ('error-magnitude')."""
    return [flag[2:] for option in teaching_options(spec) for flag in option.spellings]


def read_option_value(option: CommandOption, text: str) -> Any:
    """An option's value from its text as a command line gives it ('true' or 'false' for a
    boolean); ConfigError (an OptionError) naming the option for a text it refuses."""
    flag = option.flags[0]
    if option.keywords.get("action") is argparse.BooleanOptionalAction:
        if text.lower() not in ("true", "false"):
            raise OptionError(f"argument {flag}: must be true or false, got {text!r}")
        return text.lower() == "true"
    read = option.keywords.get("type", str)
    try:
        value = read(text)
    except (argparse.ArgumentTypeError, ValueError) as error:  # argparse's words for its own types
        said = f"invalid {read.__name__} value: {text!r}" if read in (int, float) else str(error)
        raise OptionError(f"argument {flag}: {said}") from None
    choices = option.keywords.get("choices")
    if choices is not None and value not in choices:
        raise OptionError(f"argument {flag}: invalid choice: {value!r} (choose from "
                          f"{', '.join(repr(choice) for choice in choices)})")
    return value


def user_layer_of(spec: TaskSpec, pairs: Sequence[tuple[str, str]]) -> UserLayer:
    """The user layer of (option name without dashes, text) pairs, as a sweep's grid point gives
    them ('error-magnitude', '0.1'; 'preset', 'paper'). OptionError for a name that is no setting
    or a text its option refuses."""
    by_name = {option.flags[0][2:]: option for option in teaching_options(spec)}
    values: dict[str, Any] = {}
    choices: dict[str, Any] = {}
    for name, text in pairs:
        negated = by_name.get(name.removeprefix("no-")) if name.startswith("no-") and name not in by_name else None
        option = by_name.get(name) if negated is None else negated
        if option is None or (option.dest not in setting_keys(spec) and option.dest not in ("preset", "teacher_preset")):
            raise OptionError(f"--{name} is no setting of a {spec.name} session")
        if negated is not None and negated.keywords.get("action") is not argparse.BooleanOptionalAction:
            raise OptionError(f"--{name} is no setting of a {spec.name} session")
        value = read_option_value(option, text)
        if negated is not None:  # --no-centred-input=true: centred_input False
            value = not value
        (choices if option.dest in ("preset", "teacher_preset") else values)[option.dest] = value
    return UserLayer(values, choices.get("preset"), choices.get("teacher_preset"))
