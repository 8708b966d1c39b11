"""Command-line options generated from configuration dataclasses, one option per field."""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import re
import math
import shutil
import textwrap
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from dcoach.errors import OptionError


@lru_cache(maxsize=None)
def field_docs(cls: type) -> dict[str, str]:
    """The docstring under each field of a dataclass, read from its source."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    docs: dict[str, str] = {}
    body = tree.body[0].body
    for previous, node in zip(body, body[1:]):
        if (isinstance(previous, ast.AnnAssign) and isinstance(previous.target, ast.Name)
                and isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant)
                and isinstance(node.value.value, str)):
            docs[previous.target.id] = " ".join(node.value.value.split())
    return docs


def _scalar_fields(cls: type) -> list[tuple[dataclasses.Field, Any]]:
    """The fields given on the command line, each with how its text is read: the scalar fields
    by their type, and any field whose metadata names a `parse` function by that."""
    hints = typing.get_type_hints(cls)
    return [(f, f.metadata.get("parse", hints[f.name])) for f in dataclasses.fields(cls)
            if hints[f.name] in (int, float, str, bool) or "parse" in f.metadata]


def option_name(field: dataclasses.Field) -> str:
    """The option of a field: field.metadata['flag'] if given, else --the-field-name."""
    return field.metadata.get("flag", "--" + field.name.replace("_", "-"))


def first_sentence(text: str) -> str:
    """The first sentence of a field's docstring: what `--help` shows, on one line (the rest is in
    docs/options.md). It ends at the first '. ' that is not part of 'e.g. ' or 'i.e. '."""
    return re.split(r"(?<!e\.g)(?<!i\.e)\.\s", text, maxsplit=1)[0].rstrip(".")


METAVARS = {int: "N", float: "X", str: "TEXT"}
"""The placeholder of a generated option's value in --help, by the field's type."""


class CompactHelpFormatter(argparse.HelpFormatter):
    """--help with each option and its one-line help side by side (at least 100 columns wide)."""

    def __init__(self, prog: str):
        super().__init__(prog, max_help_position=36, width=max(100, min(shutil.get_terminal_size().columns, 150)))

    def _format_action_invocation(self, action: argparse.Action) -> str:
        """--[no-]name for a boolean option (its two spellings in full take a line of their own)."""
        if isinstance(action, argparse.BooleanOptionalAction) and len(action.option_strings) == 2:
            return action.option_strings[0].replace("--", "--[no-]", 1)
        return super()._format_action_invocation(action)

    def _format_action(self, action: argparse.Action) -> str:
        """An option whose name is longer than the help column: its help after it on the same line
        where both fit (argparse would start the help on the next line)."""
        text = super()._format_action(action)
        lines = text.splitlines()
        if len(lines) == 2 and lines[0].strip() == self._format_action_invocation(action):
            joined = f"{lines[0]}  {lines[1].strip()}"
            if len(joined) <= self._width:
                return joined + "\n"
        return text

    def _split_lines(self, text: str, width: int) -> list[str]:
        """Wrap at spaces only: an option's name or a value such as hg-dagger stays whole."""
        return textwrap.wrap(" ".join(text.split()), width, break_on_hyphens=False)


class CompactRawDescriptionHelpFormatter(argparse.RawDescriptionHelpFormatter, CompactHelpFormatter):
    """CompactHelpFormatter that prints the description as written (a command's docstring)."""


class CommandParser(argparse.ArgumentParser):
    """An ArgumentParser whose usage is one line, in --help and before an error (not every option).

    short_usage: the usage line's arguments after the program's name (default: "[options]")."""

    def __init__(self, *args: Any, short_usage: str = "[options]", raise_errors: bool = False, **kwargs: Any):
        kwargs.setdefault("formatter_class", CompactHelpFormatter)
        super().__init__(*args, usage=f"%(prog)s {short_usage}", **kwargs)
        self.short_usage = short_usage
        self.raise_errors = raise_errors
        """Whether a refused command line raises OptionError (the caller says it) rather than exits."""

    def error(self, message: str) -> typing.NoReturn:
        if self.raise_errors:
            raise OptionError(message)
        self.usage_error(message)

    def usage_error(self, message: str) -> typing.NoReturn:
        """Exit with status 2: the usage line and `message`."""
        self.exit(2, f"usage: {self.prog} {self.short_usage}   (--help lists the options)\n"
                     f"{self.prog}: error: {message}\n")


def integer_in(low: int, high: int | None = None, allowed: str | None = None) -> Callable[[str], int]:
    """An argparse `type=` for an integer in [low, high] (no upper bound when high is None): any
    other text is refused with a usage error that says what is allowed (`allowed`, if given)."""
    allowed = allowed or (f"an integer from {low} to {high}" if high is not None else f"an integer >= {low}")

    def integer(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {allowed}, got {text!r}") from None
        if value < low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"must be {allowed}, got {value}")
        return value
    return integer


def number_above(low: float, inclusive: bool = False, allowed: str | None = None) -> Callable[[str], float]:
    """An argparse `type=` for a finite number > low (>= low if inclusive)."""
    allowed = allowed or f"a number {'>=' if inclusive else '>'} {low:g}"

    def number(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {allowed}, got {text!r}") from None
        if not (math.isfinite(value) and (value >= low if inclusive else value > low)):
            raise argparse.ArgumentTypeError(f"must be {allowed}, got {value:g}")
        return value
    return number


def given_path(text: str) -> Path:
    """An argparse `type=` for a path that must not be empty (an empty one would mean the current
    folder without saying so)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("needs a path, got an empty one (for the current folder, give '.')")
    return Path(text)


def folder_path(text: str) -> Path:
    """An argparse `type=` for a folder to write into: not empty, and not an existing file."""
    path = given_path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is a file, not a folder: give a folder (it is made if missing)")
    return path


def file_path(text: str) -> Path:
    """An argparse `type=` for a file to write: not empty, and not an existing folder."""
    path = given_path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is a folder: give the file's name (e.g. {path / 'arm.toml'})")
    return path


def _said_type(parse: Callable[[str], Any]) -> Callable[[str], Any]:
    """`parse` as an argparse `type=` whose ValueError's message is the error shown (argparse
    would show only "invalid parse_per_dimension value", the function's name)."""
    def read(text: str) -> Any:
        try:
            return parse(text)
        except ValueError as error:
            raise argparse.ArgumentTypeError(str(error)) from None
    return read


@dataclass(frozen=True)
class CommandOption:
    """One option of a command as data: `add_to` gives it to argparse; the docs, the checks and a
    sweep's grid read it here (argparse keeps its own records private)."""

    flags: tuple[str, ...]
    dest: str
    group: str
    """The title of its group in --help."""
    default: Any = None
    """What it is when not given; for a setting, the class's default (the layers may change it)."""
    keywords: Mapping[str, Any] = field(default_factory=dict)
    """add_argument's other keywords (type, action, choices, metavar, help with '%(default)s')."""
    full_help: str = ""
    """Its whole description (docs/options.md); '' where the help line says it all."""
    exclusive: str | None = None
    """The name of the mutually exclusive set it belongs to (None: none)."""

    @property
    def spellings(self) -> tuple[str, ...]:
        """Its flags as a command line takes them (--name and --no-name for a boolean)."""
        if self.keywords.get("action") is argparse.BooleanOptionalAction:
            return tuple(spelling for flag in self.flags for spelling in (flag, "--no-" + flag[2:]))
        return self.flags

    def add_to(self, group: Any, shown: Any = argparse.SUPPRESS) -> argparse.Action:
        """Add it to an argparse group. With `shown` left out, the option has no default in the
        namespace (only what was given is there) and its help names the default `self.default`."""
        keywords = dict(self.keywords)
        if shown is argparse.SUPPRESS and "help" in keywords:
            keywords["help"] = keywords["help"].replace("%(default)s", str(self.default).replace("%", "%%"))
        return group.add_argument(*self.flags, dest=self.dest, default=shown, **keywords)


def config_options(cls: type, title: str, skip: tuple[str, ...] = (),
                   choices: dict[str, tuple] | None = None) -> list[CommandOption]:
    """One option per scalar field of dataclass `cls` (destination 'Cls.field', default and help
    from the class), in the group `title`."""
    docs = field_docs(cls)
    options = []
    for field_, kind in _scalar_fields(cls):
        if field_.name in skip:
            continue
        # %(default)s: the help shows the default in force (a task may override the class's).
        help_text = first_sentence(docs.get(field_.name, "")).replace("%", "%%") + " (default: %(default)s)"
        if kind is bool:
            keywords: dict[str, Any] = {"action": argparse.BooleanOptionalAction, "help": help_text}
        else:
            keywords = {"type": kind if kind in (int, float, str) else _said_type(kind), "help": help_text,
                        "choices": (choices or {}).get(field_.name),
                        "metavar": None if field_.name in (choices or {}) else field_.metadata.get(
                            "metavar", METAVARS.get(kind, "X[,X...]"))}
        options.append(CommandOption((option_name(field_),), f"{cls.__name__}.{field_.name}", title, field_.default,
                                     keywords, docs.get(field_.name, "")))
    return options


def add_config_options(parser: argparse.ArgumentParser | argparse._ArgumentGroup, cls: type, title: str | None = None,
                       skip: tuple[str, ...] = (), choices: dict[str, tuple] | None = None) -> None:
    """Add one option per scalar field of dataclass `cls` (defaults and help from the class), in a
    new group `title`, or in `parser` itself when it is a group already and title is None."""
    group = parser.add_argument_group(title) if title is not None else parser
    for option in config_options(cls, title or "", skip, choices):
        option.add_to(group, option.default)


def config_from_args(cls: type, args: argparse.Namespace, **overrides: Any) -> Any:
    """An instance of `cls` from the options added by `add_config_options`."""
    given = vars(args)  # an option left at argparse.SUPPRESS is absent
    values = {f.name: given[f"{cls.__name__}.{f.name}"] for f, _ in _scalar_fields(cls)
              if f"{cls.__name__}.{f.name}" in given}
    values.update(overrides)
    return cls(**values)
