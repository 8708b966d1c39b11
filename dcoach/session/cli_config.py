"""Command-line options generated from configuration dataclasses, one option per field."""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import textwrap
import typing
from functools import lru_cache
from typing import Any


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


def _scalar_fields(cls: type) -> list[tuple[dataclasses.Field, type]]:
    hints = typing.get_type_hints(cls)
    return [(f, hints[f.name]) for f in dataclasses.fields(cls) if hints[f.name] in (int, float, str, bool)]


def option_name(field: dataclasses.Field) -> str:
    """The option of a field: field.metadata['flag'] if given, else --the-field-name."""
    return field.metadata.get("flag", "--" + field.name.replace("_", "-"))


def add_config_options(parser: argparse.ArgumentParser, cls: type, title: str,
                       skip: tuple[str, ...] = (), choices: dict[str, tuple] | None = None) -> None:
    """Add one option per scalar field of dataclass `cls` (defaults and help from the class)."""
    group = parser.add_argument_group(title)
    docs = field_docs(cls)
    for field, kind in _scalar_fields(cls):
        if field.name in skip:
            continue
        default = field.default
        # %(default)s: argparse shows the default in force (a task may override the class's).
        help_text = docs.get(field.name, "").replace("%", "%%") + " (default: %(default)s)"
        if kind is bool:
            group.add_argument(option_name(field), dest=f"{cls.__name__}.{field.name}",
                               action=argparse.BooleanOptionalAction, default=default, help=help_text)
        else:
            group.add_argument(option_name(field), dest=f"{cls.__name__}.{field.name}", type=kind,
                               default=default, help=help_text,
                               choices=(choices or {}).get(field.name),
                               metavar=None if field.name in (choices or {}) else field.name.upper())


def config_from_args(cls: type, args: argparse.Namespace, **overrides: Any) -> Any:
    """An instance of `cls` from the options added by `add_config_options`."""
    values = {f.name: getattr(args, f"{cls.__name__}.{f.name}") for f, _ in _scalar_fields(cls)
              if hasattr(args, f"{cls.__name__}.{f.name}")}
    values.update(overrides)
    return cls(**values)
