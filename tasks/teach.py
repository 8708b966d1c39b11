"""The teaching command shared by every task: parse options, teach, report, record, save, write outputs."""

from __future__ import annotations

import argparse
import copy
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from dcoach.agent import VARIANTS, AgentConfig, PretrainStats, check_variant_observation
from dcoach.checkpoint import Policy, save_policy
from dcoach.coach import CoachConfig
from dcoach.learners import Agent, make_agent
from dcoach.networks import NetworkConfig
from dcoach.config_io import config_from_dict, config_to_dict
from dcoach.arm.calibration import EXAMPLE_CALIBRATION
from dcoach.errors import ConfigError, DCoachError, DeviceError, SessionError
from dcoach.session import (POLICY_FILE, CorrectionLog, SessionConfig, SessionRecord, SessionResult, SessionStore,
                            TeachingSession, add_config_options, config_from_args, run_session, write_costs,
                            write_summary)
from dcoach.session.background import BackgroundWriter
from dcoach.session.keys import KeyboardTeacher, KeyMap
from dcoach.teachers import SimulatedTeacher, TeacherConfig
from dcoach.session.cli_config import CommandParser
from dcoach.viz import KEYBOARD_MODES, LOOPBACK, RERUN_TARGETS, open_front_end, open_recorder, parse_rerun_target
from tasks.summaries import reference_costs, success_summary, summarise

TEACHERS = ("sim", "keyboard")
BACKENDS = ("sim", "real")
"""Teachers available from the command line."""

RESUMABLE_OPTIONS = ("SessionConfig.minutes", "SessionConfig.progress_seconds", "SessionConfig.save_seconds",
                     "SessionConfig.torch_threads", "SessionConfig.quiet", "SessionConfig.final_seconds",
                     "SessionConfig.success_seconds")
"""Settings that a resumed session may change (the others are the session's own, kept from its start)."""


def build_parser(task_name: str, env_config_cls: type, task_config_cls: type,
                 defaults: dict[str, Any] | None = None) -> argparse.ArgumentParser:
    """The task's command line, its options grouped by what they set; `defaults` overrides option
    defaults by destination ('CoachConfig.rbf_dimensions': '3,4,5,6')."""
    parser = CommandParser(
        prog=f"python -m tasks.{task_name}", short_usage="--teacher sim|keyboard [options]",
        description=f"Teach the {task_name} an image-based policy with Enhanced D-COACH.",
        epilog="Every option in full: docs/options.md. Teaching by hand, sessions and resuming: docs/teaching.md; "
               "the real arm and its emulator: docs/real-arm.md.")
    session = parser.add_argument_group("session")
    session.add_argument("--teacher", required=True, choices=TEACHERS,
                         help="who corrects the policy: sim (the simulated teacher) or keyboard (you, in real time)")
    session.add_argument("--out", type=Path, default=None, metavar="DIR",
                         help="write summary.json, costs.csv and policy.pt to DIR")
    folder = session.add_mutually_exclusive_group()
    folder.add_argument("--session", type=Path, default=None, metavar="DIR",
                        help="keep the whole teaching state in DIR (saved throughout; --resume DIR continues it)")
    folder.add_argument("--resume", type=Path, default=None, metavar="DIR",
                        help="continue the session kept in DIR up to --minutes of teacher time in all")
    add_config_options(session, SessionConfig)
    agent = parser.add_argument_group("agent")
    add_config_options(agent, AgentConfig, choices={"variant": VARIANTS})
    add_config_options(agent, NetworkConfig)
    add_config_options(agent, CoachConfig)
    teacher = parser.add_argument_group("teacher")
    add_config_options(teacher, TeacherConfig)
    teacher.add_argument("--keyboard", choices=KEYBOARD_MODES, default="auto",
                         help="--teacher keyboard: a window, the terminal, or auto (a window if one opens) "
                              "(default: auto)")
    teacher.add_argument("--key-map", type=Path, default=None, metavar="FILE",
                         help="--teacher keyboard: a TOML key map (default: the arrow keys in image axes)")
    add_config_options(parser, env_config_cls, "environment",
                       choices={"obs": ("image", "state")} if hasattr(env_config_cls, "obs") else None)
    add_config_options(parser, task_config_cls, f"task ({task_name})")
    device = parser.add_argument_group("device (--backend real)")
    device.add_argument("--backend", choices=BACKENDS, default="sim",
                        help="sim: the MuJoCo simulation; real: servos on --port, the camera --camera (default: sim)")
    device.add_argument("--port", default=None, help="the servo bus, e.g. /dev/ttyUSB0 (default: the calibration's)")
    device.add_argument("--camera", default=None, metavar="SOURCE",
                        help="the overhead camera: a device index, a device path, a video file or a stream URL")
    device.add_argument("--calibration", type=Path, default=EXAMPLE_CALIBRATION, metavar="FILE",
                        help="the arm's calibration, TOML (default: the example, which matches the emulator)")
    recording = parser.add_argument_group("recording")
    recording.add_argument("--rerun", default=None, metavar="|".join(RERUN_TARGETS),
                           help="record with rerun: save:PATH.rrd, spawn a viewer, or serve a web viewer")
    recording.add_argument("--rerun-bind", default=LOOPBACK, metavar="ADDRESS",
                           help="--rerun serve: the address to listen on; another than 127.0.0.1 opens the viewer "
                                "and the camera images to the network, unauthenticated (default: %(default)s)")
    recording.add_argument("--rerun-frame-every", type=int, default=10, metavar="STEPS",
                           help="log the full camera frame and the reconstruction every STEPS steps (default: 10)")
    if defaults:
        parser.set_defaults(**defaults)
    return parser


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


def _progress_printer(task_name: str, variant: str, seed: int, minutes: float):
    previous = {"sim": None, "wall": None}

    def speed(sim_seconds: float, wall_seconds: float) -> str:
        """The real-time factor since the last line (which shows a slowdown), and over the whole run."""
        overall = sim_seconds / max(wall_seconds, 1e-9)
        if previous["sim"] is None or wall_seconds <= previous["wall"]:
            text = f"realtime x{overall:.1f}"
        else:
            recent = (sim_seconds - previous["sim"]) / (wall_seconds - previous["wall"])
            text = f"realtime x{recent:.1f} recently, x{overall:.1f} overall"
        previous["sim"], previous["wall"] = sim_seconds, wall_seconds
        return text

    def report(sim_seconds: float, record: SessionRecord, agent: Agent, wall_seconds: float) -> None:
        recent = record.cost[-600:]
        if record.demonstration and record.demonstration[-1]:
            print(f"[{task_name} {variant} seed {seed}] {sim_seconds / 60:5.1f}/{minutes:g} min  demonstrating"
                  f"  cost {np.mean(recent):.4f}  {speed(sim_seconds, wall_seconds)}", flush=True)
            return
        frozen = "frozen" if agent.encoder_frozen else "training"
        if not getattr(getattr(agent, "network", None), "has_autoencoder", False):
            frozen = "-"  # COACH, or D-COACH on states: no encoder
        ae = "  ae_error -" if np.isnan(agent.ae_error) else f"  ae_error {agent.ae_error:.5f}"
        print(f"[{task_name} {variant} seed {seed}] {sim_seconds / 60:5.1f}/{minutes:g} min"
              f"  cost {np.mean(recent):.4f}  corrections {int(np.sum(record.corrected)):5d}"
              f"{ae}  encoder {frozen}  {speed(sim_seconds, wall_seconds)}", flush=True)
    return report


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

    def manifest(self) -> dict[str, Any]:
        return {"seed": self.session.seed, "agent_seed": self.agent_seed, "teacher_seed": self.teacher_seed,
                "settings": {"agent": config_to_dict(self.agent), "teacher": config_to_dict(self.teacher),
                             "env": config_to_dict(self.env), "task": config_to_dict(self.task),
                             "coach": config_to_dict(self.coach)}}

    def check(self) -> None:
        """Raise ConfigError for settings that make no sense together."""
        check_variant_observation(self.agent.variant, getattr(self.env, "obs", "image"))
        if self.agent.demonstrates and self.agent.demonstration_minutes >= self.session.minutes:
            raise ConfigError(f"the demonstration ({self.agent.demonstration_minutes:g} min) is part of the "
                              f"teacher time (--minutes {self.session.minutes:g}) and must be shorter than it, so "
                              "that corrections follow it")


def settings_from_args(args: argparse.Namespace, env_config_cls: type, task_config_cls: type) -> SessionSettings:
    session = config_from_args(SessionConfig, args)
    rng = np.random.default_rng(session.seed)
    agent = config_from_args(AgentConfig, args, network=config_from_args(NetworkConfig, args))
    return SessionSettings(session=session, agent=agent,
                           teacher=config_from_args(TeacherConfig, args),
                           env=config_from_args(env_config_cls, args), task=config_from_args(task_config_cls, args),
                           agent_seed=int(rng.integers(2**31)), teacher_seed=int(rng.integers(2**31)),
                           coach=config_from_args(CoachConfig, args))


def settings_for_resume(args: argparse.Namespace, given: set[str], manifest: dict[str, Any],
                        env_config_cls: type, task_config_cls: type) -> SessionSettings:
    """The saved session's settings, with the options a resume may change taken from `args`.
    An option given that would change the session's own settings raises ConfigError."""
    saved = manifest["settings"]
    try:
        settings = SessionSettings(
            session=config_from_args(SessionConfig, args, seed=manifest["seed"]),
            agent=config_from_dict(AgentConfig, saved["agent"]),
            teacher=config_from_dict(TeacherConfig, saved["teacher"]),
            env=config_from_dict(env_config_cls, saved["env"]), task=config_from_dict(task_config_cls, saved["task"]),
            agent_seed=manifest["agent_seed"], teacher_seed=manifest["teacher_seed"],
            coach=config_from_dict(CoachConfig, saved.get("coach", {})))
    except (KeyError, TypeError, ConfigError) as error:
        raise SessionError(f"the session's settings cannot be read by this version: {error}") from error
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


def real_backend(args: argparse.Namespace) -> Callable:
    """The backend factory of --backend real (the calibration is read now, the devices opened
    when the env is made)."""
    from dcoach.arm.calibration import Calibration
    from dcoach.arm.real import RealBackend
    if args.camera is None:
        raise ConfigError("--backend real needs --camera SOURCE (a device index, a device path, a video file "
                          "or a stream URL; python -m tasks.emulate prints one)")
    calibration = Calibration.load(args.calibration)
    return lambda scene, ee_height: RealBackend(scene, calibration, ee_height, args.camera, args.port)


def make_teacher(args: argparse.Namespace, env, settings: SessionSettings):
    """The simulated teacher, or a human at the keyboard (a window or the terminal)."""
    if args.teacher == "sim":
        return SimulatedTeacher(settings.teacher, np.random.default_rng(settings.teacher_seed))
    key_map = KeyMap.from_file(args.key_map) if args.key_map is not None else KeyMap.arrows()
    if key_map.action_size != env.action_space.shape[0]:
        raise ConfigError(f"the key map corrects {key_map.action_size} action dimensions; this task has "
                          f"{env.action_space.shape[0]}")
    return KeyboardTeacher(key_map, open_front_end(args.keyboard, env.unwrapped, key_map))


def write_outputs(out: Path, task_name: str, summary: dict[str, Any], record: SessionRecord,
                  network: Policy, seed: int) -> None:
    """summary.json, costs.csv and policy.pt in `out`."""
    write_summary(out, summary)
    write_costs(out, record)
    save_policy(out / POLICY_FILE, network, task_name, metadata={"variant": summary["variant"], "seed": seed})


def session_saver(store: SessionStore, log: CorrectionLog, task_name: str,
                  config: SessionConfig) -> Callable[[TeachingSession, bool], None]:
    """save(session, final) for run_session: a snapshot of the session is taken at once; its
    files (state, new corrections, summary, costs, policy) are written in the background, or
    before returning when final."""
    writer = BackgroundWriter()

    def save(session: TeachingSession, final: bool) -> None:
        state = session.state_dict()  # a deep copy: the loop may go on while it is written
        corrections = log.take()
        record = SessionRecord.from_state(session.record.state_dict())
        network = copy.deepcopy(session.agent.policy)
        result = SessionResult(record=record, wall_seconds=session.wall_seconds)
        running = summarise(task_name, session.agent, config, session.env.unwrapped.config.control_hz, result,
                            None, None)

        def write() -> None:
            store.save(state, corrections)
            write_outputs(store.directory, task_name, running, record, network, session.seed)

        writer.submit(write, on_error=lambda error: log.give_back(corrections))
        if final:
            writer.wait()
    return save


def finish_session(task_name: str, env, session: TeachingSession, config: SessionConfig, result: SessionResult,
                   outs: Sequence[Path]) -> dict[str, Any]:
    """Measure the references, print the summary and write the output files of a session."""
    agent = session.agent
    window = result.record.window(config.final_seconds)
    teacher_cost, home_cost = reference_costs(env, config.seed, result.record, window)
    summary = summarise(task_name, agent, config, env.unwrapped.config.control_hz, result, teacher_cost, home_cost)
    if getattr(env.unwrapped.task, "episodic_success", False):
        summary.update(success_summary(env, config, result.record))
    if hasattr(env.unwrapped.sim, "report"):
        summary["device"] = env.unwrapped.sim.report()

    label = f"[{task_name} {agent.config.variant} seed {config.seed}]"
    references = "" if teacher_cost is None else f" (teacher {teacher_cost:.4f}, home {home_cost:.4f})"
    print(f"{label} done: final cost {summary['final_cost']:.4f}{references}, {summary['corrections']} corrections"
          f" in {summary['steps']} steps, {summary['wall_s']:.1f} s wall, realtime x{summary['realtime_factor']:.1f}")
    if summary.get("success_rate") is not None:
        teacher_rate = summary["teacher_success_rate"]
        print(f"{label} success rate {summary['success_rate']:.2f} over the last {summary['episodes_scored']} episodes"
              + ("" if teacher_rate is None else f" (teacher {teacher_rate:.2f})"))
    elif "success_rate" in summary:
        print(f"{label} no episode has ended yet: no success rate")
    if summary.get("pretraining") is not None:
        print(f"{label} {pretraining_line(summary['demonstration_minutes'], PretrainStats(**summary['pretraining']))}")
    if result.pacing is not None:
        pacing = result.pacing
        print(f"{label} real time: {pacing['overruns']} of {pacing['steps']} steps overran the "
              f"{pacing['period_ms']:.0f} ms period (longest {pacing['worst_step_ms']:.0f} ms); ran at "
              f"x{pacing['realtime_factor']:.2f} real time, {pacing['behind_s']:.1f} s behind in all")
    for out in outs:
        write_outputs(out, task_name, summary, result.record, agent.policy, session.seed)
    if outs:
        print(" and ".join(f"wrote {out}/ (summary.json, costs.csv, {POLICY_FILE})" for out in outs), flush=True)
    else:
        print(f"nothing was saved: add --out DIR to keep summary.json, costs.csv and {POLICY_FILE}, or --session DIR "
              "to keep the whole session (resumable with --resume DIR)", flush=True)
    return summary


def pretraining_line(demonstration_minutes: float, stats: PretrainStats) -> str:
    """One line on basic D-COACH's autoencoder pre-training."""
    how = "settled" if stats.settled else "not settled, stopped at the update limit"
    return (f"autoencoder pre-trained on the {demonstration_minutes:g}-min demonstration ({stats.images} images): "
            f"reconstruction error {stats.ae_error:.5f} after {stats.updates} updates ({how}); encoder frozen, "
            "the head learns from corrections")


COACH_DEFAULTS = {"CoachConfig.rbf_dimensions": "3,4,5,6"}
"""The arm tasks' COACH grid: over the four positions of the state (end effector and object x,
y), not the joint angles, so that 5 centres a dimension make 625 features."""


def option_defaults(task_defaults: dict[str, Any] | None = None) -> dict[str, Any]:
    """The option defaults of an arm task's command, by destination: COACH_DEFAULTS and the
    task's own (a task module's TEACHING_DEFAULTS) on top."""
    return {**COACH_DEFAULTS, **(task_defaults or {})}


def run_teaching_command(task_name: str, make_env: Callable[..., Any], env_config_cls: type,
                         task_config_cls: type, argv: Sequence[str] | None = None,
                         defaults: dict[str, Any] | None = None) -> dict[str, Any]:
    """Parse `argv`, teach a policy on the task, print progress and a summary, write the output
    files; with --session or --resume keep the session's folder saved throughout.

    `defaults` overrides option defaults (by destination; the arm tasks: `option_defaults`).
    Bad options, and a session folder that cannot be used, exit with status 2 and a message
    naming what is wrong and what is allowed; nothing in the folder is changed then.
    """
    parser = build_parser(task_name, env_config_cls, task_config_cls,
                          COACH_DEFAULTS if defaults is None else defaults)
    args = parser.parse_args(argv)
    store, saved_state = None, None
    try:
        if args.resume is not None:
            store, saved_state = SessionStore.open(args.resume, task=task_name)
            settings = settings_for_resume(args, explicit_options(parser, argv), store.manifest,
                                           env_config_cls, task_config_cls)
        else:
            settings = settings_from_args(args, env_config_cls, task_config_cls)
        settings.check()
        rerun_target = parse_rerun_target(args.rerun, args.rerun_bind) if args.rerun is not None else None
        if args.rerun_frame_every < 1:
            raise ConfigError(f"--rerun-frame-every must be >= 1 step, got {args.rerun_frame_every}")
        if args.key_map is not None:
            KeyMap.from_file(args.key_map)  # a bad file is refused before anything starts
        backend = real_backend(args) if args.backend == "real" else None
        if args.session is not None:
            SessionStore.refuse_existing(args.session)
    except DCoachError as error:
        parser.error(str(error))
    config = settings.session
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)

    torch.set_num_threads(config.threads)
    try:
        env = make_env(config=settings.env, task=settings.task, backend=backend)
    except DeviceError as error:
        print(f"error: {error}", file=sys.stderr)
        raise SystemExit(1)
    try:
        agent = make_agent(env.observation_space, env.action_space.shape[0], settings.agent, settings.coach,
                           seed=settings.agent_seed)
        teacher = make_teacher(args, env, settings)
    except DCoachError as error:
        env.close()
        parser.error(str(error))
    if args.session is not None:
        store = SessionStore.create(args.session, task_name, settings.manifest())
    on_pretrained = None
    if not config.quiet:
        def on_pretrained(stats: PretrainStats) -> None:
            print(f"[{task_name} basic seed {config.seed}] {pretraining_line(settings.agent.demonstration_minutes, stats)}",
                  flush=True)
    session = TeachingSession(env, agent, teacher, config.seed, on_pretrained=on_pretrained)
    if saved_state is not None:
        session.load_state_dict(saved_state)
        print(f"[{task_name}] resumed {store.directory} at {session.steps * session.period / 60:.2f} of "
              f"{config.minutes:g} minutes, {session.corrections} corrections", flush=True)

    log = CorrectionLog()
    save = None
    if store is not None:
        save = session_saver(store, log, task_name, config)
        save(session, True)  # the folder holds a resumable session from the first step on

    progress = None if config.quiet else _progress_printer(task_name, settings.agent.variant, config.seed,
                                                            config.minutes)
    recorder = (open_recorder(rerun_target, env.unwrapped, frame_every=args.rerun_frame_every)
                if rerun_target is not None else None)
    # A person at the keyboard is also shown the steps, gives commands, and is paced in real time.
    human = teacher if isinstance(teacher, KeyboardTeacher) else None
    observers = [log] + ([recorder] if recorder else []) + ([human] if human else [])
    completed = False
    try:
        result = run_session(session, config, progress, observers=observers, controls=human,
                             pace=human is not None, save=save)
        if human is not None:
            human.close()  # the terminal back to normal before the summary is printed
        if result.steps == 0:
            print(f"[{task_name}] stopped before the first step: nothing to write", file=sys.stderr)
            raise SystemExit(130)
        if result.interrupted:
            print(f"[{task_name}] stopped ({result.stopped_by}) after {result.simulated_seconds / 60:.2f} "
                  "simulated minutes: writing what was done", file=sys.stderr)
        if store is not None and result.interrupted:
            print(f"[{task_name}] continue with: python -m tasks.{task_name} --teacher {args.teacher} "
                  f"--resume {store.directory}", file=sys.stderr)
        outs = [path for path in (args.out, store.directory if store else None) if path is not None]
        summary = finish_session(task_name, env, session, config, result, outs)
        completed = True
    finally:
        if human is not None:
            human.close()  # again after an exception (closing twice is harmless)
        env.close()
        if recorder is not None:
            recorder.close(keep_serving=completed)  # a served recording stays up until Ctrl-C
    return summary


EXIT_STATUS = {None: 0, "teacher": 0, "SIGINT": 130, "SIGTERM": 143}
"""Exit status by what ended the session."""


def main_for(task_name: str, make_env, env_config_cls, task_config_cls,
             task_defaults: dict[str, Any] | None = None) -> Callable[[], None]:
    """A `main()` for a task module; `task_defaults`: its TEACHING_DEFAULTS (see option_defaults)."""
    def main(argv: Sequence[str] | None = None) -> None:
        try:
            summary = run_teaching_command(task_name, make_env, env_config_cls, task_config_cls, argv,
                                           option_defaults(task_defaults))
        except KeyboardInterrupt:  # outside the session loop, e.g. while building the env
            print("interrupted", file=sys.stderr)
            raise SystemExit(130)
        except DeviceError as error:  # the arm is stopped (torque off), the session saved if kept
            print(f"\nerror: {error}", file=sys.stderr)
            raise SystemExit(1)
        status = EXIT_STATUS[summary["stopped_by"]]
        if status:
            raise SystemExit(status)
    return main
