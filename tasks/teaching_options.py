"""A teaching command's options, generated from the session's dataclasses (one a setting) beside
the command's own (who teaches, folders, device, recording): one table that --help, the command
line, the sweeps' grids and docs/options.md all read."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from dcoach.agent import AgentConfig
from dcoach.arm.calibration import EXAMPLE_CALIBRATION
from dcoach.arm.clutter import SCENES
from dcoach.arm.env import OBSERVATIONS
from dcoach.coach import CoachConfig
from dcoach.networks import ENCODER_OUTPUTS, NetworkConfig
from dcoach.policy_teacher import usage as teacher_kind_usage
from dcoach.registry import TaskSpec
from dcoach.registry.preset_tables import DEFAULT_PRESET, PRESETS
from dcoach.session import SessionConfig
from dcoach.session.cli_config import CommandOption, config_options, folder_path, given_path, integer_in
from dcoach.session.outputs import steps_file
from dcoach.session.settings import DEFAULT_TEACHER_PRESET
from dcoach.teachers import TEACHER_PRESETS, TeacherConfig
from dcoach.variants import variant_names
from dcoach.viz import KEYBOARD_MODES, LOOPBACK, RERUN_TARGETS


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


def option_names(spec: TaskSpec) -> list[str]:
    """The options a teaching session of `spec` takes, without their dashes ('error-magnitude')."""
    return [flag[2:] for option in teaching_options(spec) for flag in option.spellings]


def option_flag(spec: TaskSpec, key: str) -> str:
    """The command-line flag of a setting's key ('AgentConfig.replay_interval' -> '--replay-interval')."""
    return next(option.flags[0] for option in teaching_options(spec) if option.dest == key)
