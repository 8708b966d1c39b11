"""A teaching command line read into a session's request: argparse over the option table, which
says which options were given (the user layer), --help with the defaults the line chooses, and
option texts (a sweep's grid point) read as the command line reads them."""

from __future__ import annotations

import argparse
import typing
from collections.abc import Mapping, Sequence
from typing import Any

from dcoach.errors import OptionError
from dcoach.registry import TaskSpec
from dcoach.session.cli_config import CommandOption, CommandParser
from dcoach.session.settings import UserLayer, layered_settings, setting_keys
from tasks.session_request import SessionRequest, request_from_options
from tasks.teaching_options import teacher_usage, teaching_options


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
