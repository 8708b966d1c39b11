"""A teaching command's settings: its options, the settings of a new or resumed session, checked
in one place before anything starts (`plan_session`)."""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import io
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dcoach.agent import AgentConfig
from dcoach.arm.calibration import EXAMPLE_CALIBRATION, Calibration
from dcoach.arm.clutter import SCENES
from dcoach.arm.env import OBSERVATIONS
from dcoach.coach import CoachConfig
from dcoach.config_io import config_from_dict, config_to_dict
from dcoach.errors import ConfigError, DCoachError, SessionError
from dcoach.networks import NetworkConfig
from dcoach.session import SessionConfig, SessionStore, add_config_options, config_from_args
from dcoach.session.cli_config import CommandParser, folder_path, given_path, integer_in
from dcoach.session.outputs import COSTS_FILE, POLICY_FILE, REWARDS_FILE, SUMMARY_FILE, steps_file
from dcoach.session.keys import KeyMap
from dcoach.tasks import TaskSpec
from dcoach.tasks.presets import DEFAULT_PRESET, PRESETS, preset_defaults
from dcoach.folders import check_writable, refuse_kind
from dcoach.policy_teacher import PREFIX, TeacherSource, checkpoint_digest, load_teacher_policy
from dcoach.policy_teacher import usage as teacher_kind_usage
from dcoach.teachers import TEACHER_PRESETS, TeacherConfig
from dcoach.variants import variant_names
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


def build_parser(spec: TaskSpec, preset: str = DEFAULT_PRESET, teacher_preset: str = "ideal",
                 scene: str = "plain") -> argparse.ArgumentParser:
    """The task's command line, its options grouped by what they set, with the defaults of `preset`
    for the task in `scene` (`spec.preset_table`) and of the simulated teacher's `teacher_preset`
    over the dataclasses'."""
    task_name, env_config_cls, task_config_cls = spec.name, spec.env_config, spec.task_config
    guides = ["Teaching by hand, sessions and resuming: docs/teaching.md"]
    if spec.guide is not None:
        guides.append(f"this task: {spec.guide}")
    if "real" in spec.backends:
        guides.append("the real arm and its emulator: docs/real-arm.md")
    parser = CommandParser(
        prog=f"python -m tasks.{task_name}", short_usage=f"--teacher {teacher_usage(spec)} [options]",
        description=f"Teach the {task_name} an image-based policy with Enhanced D-COACH.",
        epilog=f"Every option in full: docs/options.md. {'; '.join(guides)}.")
    session = parser.add_argument_group("session")
    session.add_argument("--teacher", required=True, metavar=teacher_usage(spec),
                         help="who corrects: sim, keyboard (you)" + (" or an image policy" if "policy" in spec.teachers
                                                                     else ""))
    session.add_argument("--out", type=folder_path, default=None, metavar="DIR",
                         help=f"write summary.json, {steps_file(spec.metric)} and policy.pt to DIR")
    session.add_argument("--force", action="store_true",
                         help="let --out overwrite an earlier run's files in DIR")
    folder = session.add_mutually_exclusive_group()
    folder.add_argument("--session", type=folder_path, default=None, metavar="DIR",
                        help="keep the whole teaching state in DIR, resumable")
    folder.add_argument("--resume", type=given_path, default=None, metavar="DIR",
                        help="continue the session kept in DIR up to --minutes")
    session.add_argument("--preset", choices=PRESETS, default=DEFAULT_PRESET,
                         help="the defaults: this testbed's or the paper's (default: %(default)s)")
    add_config_options(session, SessionConfig)
    agent = parser.add_argument_group("agent")
    add_config_options(agent, AgentConfig, choices={"variant": variant_names()})
    add_config_options(agent, NetworkConfig)
    add_config_options(agent, CoachConfig)
    teacher = parser.add_argument_group("teacher")
    teacher.add_argument("--teacher-preset", choices=tuple(TEACHER_PRESETS), default="ideal",
                         help="--teacher sim: ideal (the paper's) or human (default: %(default)s)")
    add_config_options(teacher, TeacherConfig)
    teacher.add_argument("--keyboard", choices=KEYBOARD_MODES, default="auto",
                         help="--teacher keyboard: window, terminal or auto (default: auto)")
    teacher.add_argument("--key-map", type=Path, default=None, metavar="FILE",
                         help=f"keyboard keys: a TOML file or shipped map (default: {spec.key_map or 'arrows'})")
    add_config_options(parser, env_config_cls, "environment",
                       choices={"obs": OBSERVATIONS, "scene": SCENES})
    add_config_options(parser, task_config_cls, f"task ({task_name})")
    if "real" not in spec.backends:
        parser.set_defaults(backend="sim", port=None, camera=None, calibration=None)
    else:
        add_device_options(parser, spec)
    recording = parser.add_argument_group("recording")
    recording.add_argument("--rerun", default=None, metavar="|".join(RERUN_TARGETS),
                           help="record with rerun: save to a file, spawn or serve a viewer")
    recording.add_argument("--rerun-bind", default=LOOPBACK, metavar="ADDRESS",
                           help="--rerun serve: the address to listen on (default: %(default)s)")
    recording.add_argument("--rerun-frame-every", type=int, default=10, metavar="STEPS",
                           help="steps between full frames in the recording (default: 10)")
    for action in parser._actions:  # docs/options.md has these in full (tasks.options)
        if action.option_strings and action.option_strings[0] in FULL_HELP:
            action.full_help = FULL_HELP[action.option_strings[0]]
    parser.set_defaults(**preset_defaults(spec.preset_table(preset, scene)))
    parser.set_defaults(**{f"TeacherConfig.{name}": value
                           for name, (value, _) in TEACHER_PRESETS[teacher_preset].items()})
    return parser


def teacher_usage(spec: TaskSpec) -> str:
    """'sim|keyboard|policy:PATH' (policy[:PATH] where the task ships one): its --teacher values."""
    return "|".join(teacher_kind_usage(kind, spec.shipped_teacher) for kind in spec.teachers)


def add_device_options(parser: argparse.ArgumentParser, spec: TaskSpec) -> None:
    """--backend and the real arm's devices, for a task that runs on one."""
    device = parser.add_argument_group("device (--backend real)")
    device.add_argument("--backend", choices=spec.backends, default="sim",
                        help="sim (MuJoCo) or real (servos and a camera) (default: sim)")
    device.add_argument("--port", default=None, help="the servo bus, e.g. /dev/ttyUSB0 (default: the calibration's)")
    device.add_argument("--camera", default=None, metavar="SOURCE",
                        help="the overhead camera: device index or path, video file, URL")
    device.add_argument("--calibration", type=Path, default=EXAMPLE_CALIBRATION, metavar="FILE",
                        help="the arm's calibration, TOML (default: the emulator's example)")
    device.add_argument("--bus-retries", type=integer_in(0), default=None, metavar="N",
                        help="retries of a failed servo exchange (default: the calibration's)")


@dataclass(frozen=True)
class DefaultsChoice:
    """The options of a command line that decide the other options' defaults."""

    preset: str = DEFAULT_PRESET
    teacher_preset: str = "ideal"
    scene: str = "plain"


def defaults_choice(argv: Sequence[str] | None) -> DefaultsChoice:
    """What a command line gives --preset, --teacher-preset and --scene; the default for one it
    does not give, or gives a value that is not a choice (the full parse then refuses it)."""
    defaults = DefaultsChoice()
    choices = {"preset": PRESETS, "teacher_preset": tuple(TEACHER_PRESETS), "scene": SCENES}
    finder = argparse.ArgumentParser(add_help=False)
    # --teacher too, so that it is not read as an abbreviation of --teacher-preset.
    finder.add_argument("--teacher")
    for name in choices:
        finder.add_argument("--" + name.replace("_", "-"), default=getattr(defaults, name))
    try:
        with contextlib.redirect_stderr(io.StringIO()):
            found, _ = finder.parse_known_args(argv)
    except SystemExit:  # e.g. --scene without a value: the full parse says what is wrong
        return defaults
    return DefaultsChoice(**{name: getattr(found, name) if getattr(found, name) in allowed else getattr(defaults, name)
                             for name, allowed in choices.items()})


def teaching_parser(spec: TaskSpec, argv: Sequence[str] | None) -> argparse.ArgumentParser:
    """The parser of a teaching command line, its defaults those of the line's --preset,
    --teacher-preset and --scene."""
    choice = defaults_choice(argv)
    return build_parser(spec, choice.preset, choice.teacher_preset, choice.scene)


def parse_teaching_options(spec: TaskSpec, argv: Sequence[str] | None) -> tuple[argparse.ArgumentParser,
                                                                                 argparse.Namespace]:
    """(the parser, the options) of a teaching command line (`teaching_parser`)."""
    parser = teaching_parser(spec, argv)
    return parser, parser.parse_args(argv)


def explicit_options(parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> set[str]:
    """The destinations of the options given on the command line (not left at their defaults)."""
    defaults = {action: action.default for action in parser._actions}
    for action in parser._actions:
        action.default = argparse.SUPPRESS
    try:
        given = parser.parse_args(argv)
    finally:
        for action, default in defaults.items():
            action.default = default
    return set(vars(given))


@dataclass(frozen=True)
class SessionSettings:
    """Everything a session is made from; kept in its folder so that --resume rebuilds it."""

    session: SessionConfig
    agent: AgentConfig
    teacher: TeacherConfig
    env: Any
    task: Any
    agent_seed: int
    teacher_seed: int
    coach: CoachConfig = CoachConfig()
    preset: str = DEFAULT_PRESET
    """The preset whose defaults the settings started from."""
    teacher_policy: dict[str, str] | None = None
    """--teacher policy:PATH: the checkpoint's path and SHA-256 (a resume refuses another)."""

    def resolved(self) -> dict[str, Any]:
        """Every setting the session was made with, as plain values (summaries and folders keep it;
        'teacher_policy' only for a session taught by a policy)."""
        return {"agent": config_to_dict(self.agent), "teacher": config_to_dict(self.teacher),
                "env": config_to_dict(self.env), "task": config_to_dict(self.task),
                "coach": config_to_dict(self.coach),
                **({"teacher_policy": self.teacher_policy} if self.teacher_policy is not None else {})}

    def manifest(self) -> dict[str, Any]:
        return {"seed": self.session.seed, "agent_seed": self.agent_seed, "teacher_seed": self.teacher_seed,
                "preset": self.preset, "settings": self.resolved(),
                **({"teacher_policy": self.teacher_policy} if self.teacher_policy is not None else {})}

    def check(self) -> None:
        """Raise ConfigError for settings that make no sense together."""
        self.agent.spec.check_observation(getattr(self.env, "obs", "image"))  # Car Racing: images only
        if self.agent.demonstrates and self.agent.demonstration_minutes >= self.session.minutes:
            raise ConfigError(f"the demonstration ({self.agent.demonstration_minutes:g} min) is part of the "
                              f"teacher time (--minutes {self.session.minutes:g}) and must be shorter than it, so "
                              "that corrections follow it")


def settings_from_args(args: argparse.Namespace, spec: TaskSpec) -> SessionSettings:
    """A new session's settings from its command line (seeds of the agent and teacher drawn from --seed)."""
    env_config_cls, task_config_cls = spec.env_config, spec.task_config
    session = config_from_args(SessionConfig, args)
    rng = np.random.default_rng(session.seed)
    agent = config_from_args(AgentConfig, args, network=config_from_args(NetworkConfig, args))
    return SessionSettings(session=session, agent=agent,
                           teacher=config_from_args(TeacherConfig, args),
                           env=config_from_args(env_config_cls, args), task=config_from_args(task_config_cls, args),
                           agent_seed=int(rng.integers(2**31)), teacher_seed=int(rng.integers(2**31)),
                           coach=config_from_args(CoachConfig, args), preset=args.preset)


def settings_for_resume(args: argparse.Namespace, given: set[str], manifest: dict[str, Any],
                        spec: TaskSpec) -> SessionSettings:
    """The saved session's settings, with the options a resume may change taken from `args`.
    An option given that would change the session's own settings raises ConfigError."""
    env_config_cls, task_config_cls = spec.env_config, spec.task_config
    saved = manifest["settings"]
    try:
        settings = SessionSettings(
            session=config_from_args(SessionConfig, args, seed=manifest["seed"]),
            agent=config_from_dict(AgentConfig, saved["agent"]),
            teacher=config_from_dict(TeacherConfig, saved["teacher"]),
            env=config_from_dict(env_config_cls, saved["env"]), task=config_from_dict(task_config_cls, saved["task"]),
            agent_seed=manifest["agent_seed"], teacher_seed=manifest["teacher_seed"],
            coach=config_from_dict(CoachConfig, saved.get("coach", {})),
            preset=manifest.get("preset", DEFAULT_PRESET), teacher_policy=manifest.get("teacher_policy"))
    except (KeyError, TypeError, ConfigError) as error:
        raise SessionError(f"the session's settings cannot be read by this version: {error}") from error
    if "teacher_preset" in given and config_from_args(TeacherConfig, args) != settings.teacher:
        raise ConfigError(f"--teacher-preset {args.teacher_preset} differs from the session's teacher: a resumed "
                          "session keeps its settings")
    if "preset" in given and args.preset != settings.preset:
        raise ConfigError(f"--preset {args.preset} differs from the session's {settings.preset}: a resumed session "
                          "keeps its settings")
    configs = {"SessionConfig": settings.session, "AgentConfig": settings.agent,
               "NetworkConfig": settings.agent.network, "TeacherConfig": settings.teacher,
               "CoachConfig": settings.coach,
               env_config_cls.__name__: settings.env, task_config_cls.__name__: settings.task}
    for dest in sorted(given):
        if "." not in dest or dest in RESUMABLE_OPTIONS:
            continue
        owner, name = dest.split(".", 1)
        if owner in configs and getattr(args, dest) != getattr(configs[owner], name):
            raise ConfigError(f"--{name.replace('_', '-')} {getattr(args, dest)} differs from the session's "
                              f"{getattr(configs[owner], name)}: a resumed session keeps its settings (it may "
                              f"change only {', '.join('--' + o.split('.')[1].replace('_', '-') for o in RESUMABLE_OPTIONS)})")
    return settings


def arm_calibration(args: argparse.Namespace) -> Calibration:
    """The real arm's calibration: --calibration's file, with --bus-retries over its retries."""
    calibration = Calibration.load(args.calibration)
    if args.bus_retries is not None:
        calibration = dataclasses.replace(calibration, retries=args.bus_retries)
    return calibration


def real_backend(args: argparse.Namespace) -> Callable:
    """The backend factory of --backend real (the calibration is read now, the devices opened
    when the env is made)."""
    from dcoach.arm.real import RealBackend
    if args.camera is None:
        raise ConfigError("--backend real needs --camera SOURCE (a device index, a device path, a video file "
                          "or a stream URL; python -m tasks.emulate prints one)")
    calibration = arm_calibration(args)
    return lambda scene, ee_height: RealBackend(scene, calibration, ee_height, args.camera, args.port)


@dataclass(frozen=True)
class SessionPlan:
    """A teaching command's settings, checked: what `tasks.build.build_session` makes a session of."""

    spec: TaskSpec
    args: argparse.Namespace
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
    parser: argparse.ArgumentParser
    """The command line the plan was parsed from (its `error` exits with status 2 and one usage line)."""
    teacher: TeacherSource = TeacherSource("sim")
    """Who teaches (--teacher)."""

    @property
    def outs(self) -> list[Path]:
        """The folders that get the output files: --out, and the session folder."""
        folder = self.args.session if self.resumed is None else self.resumed.directory
        return [path for path in (self.args.out, folder) if path is not None]


def plan_session(spec: TaskSpec, argv: Sequence[str] | None) -> SessionPlan:
    """Parse and check a teaching command's options, applying the resume rules; bad options and a
    session folder that cannot be used exit with status 2 and a message naming what is wrong and
    what is allowed, before anything is created or changed."""
    parser, args = parse_teaching_options(spec, argv)
    store, saved_state = None, None
    try:
        teacher = TeacherSource.parse(args.teacher, spec.teachers, spec.shipped_teacher)
        if args.resume is not None:
            store, saved_state = SessionStore.open(args.resume, task=spec.name, unsaved=True)
            check_writable(store.directory, "--resume", "a session continues in its own folder: copy it to a "
                           "writable place and resume the copy")
            settings = settings_for_resume(args, explicit_options(parser, argv), store.manifest, spec)
            check_teacher_policy(settings.teacher_policy, teacher)
            refuse_finished(store.directory, saved_state, settings.session)
        else:
            settings = settings_from_args(args, spec)
            if teacher.kind == "policy":
                load_teacher_policy(teacher.path, spec.name)  # a bad checkpoint is refused before anything is made
                settings = dataclasses.replace(settings, teacher_policy={
                    "path": str(teacher.path), "sha256": checkpoint_digest(teacher.path)})
        settings.check()
        settings.agent.spec.check_teacher(teacher.kind)
        rerun = parse_rerun_target(args.rerun, args.rerun_bind) if args.rerun is not None else None
        if args.rerun_frame_every < 1:
            raise ConfigError(f"--rerun-frame-every must be >= 1 step, got {args.rerun_frame_every}")
        key_map = None
        if teacher.kind == "keyboard":
            if args.keyboard == "window" and not display_set():  # else the session runs, then fails at its end
                raise ConfigError("--keyboard window needs a display and none is set (DISPLAY and WAYLAND_DISPLAY are "
                                  "empty): use --keyboard terminal, or set DISPLAY")
            key_map = (KeyMap.from_file(args.key_map) if args.key_map is not None
                       else KeyMap.from_file(spec.key_map) if spec.key_map is not None else KeyMap.arrows())
        elif args.key_map is not None:  # else it would be ignored without a word
            raise ConfigError(f"--key-map sets the keys of --teacher keyboard; this session's teacher is "
                              f"{args.teacher}: drop --key-map, or teach with --teacher keyboard")
        real_only = [flag for flag, dest in (("--port", "port"), ("--camera", "camera"), ("--bus-retries", "bus_retries"))
                     if vars(args).get(dest) is not None]
        if args.backend != "real" and real_only:  # else they would be ignored without a word
            raise ConfigError(f"{', '.join(real_only)} set the real arm's devices; this session runs in simulation "
                              f"(--backend {args.backend}): drop them, or add --backend real")
        if args.backend == "real" and getattr(settings.env, "scene", "plain") != "plain":
            raise ConfigError(f"--scene {settings.env.scene} exists in simulation only: a real arm's scene is what "
                              "its camera sees; use --scene plain (the default) with --backend real")
        backend = real_backend(args) if args.backend == "real" else None
        if args.session is not None:
            SessionStore.refuse_existing(args.session)
        if args.out is not None and not args.force:
            refuse_used_out(args.out, store.directory if store is not None else args.session)
        if args.out is not None:
            refuse_kind(args.out, "a folder for a session's files", "--out")
            check_writable(args.out, "--out")
    except DCoachError as error:
        parser.error(str(error))
    return SessionPlan(spec=spec, args=args, settings=settings, resumed=store, saved_state=saved_state,
                       rerun=rerun, backend=backend, key_map=key_map, parser=parser, teacher=teacher)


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
