"""Configuration dataclasses to plain dicts (JSON-ready) and back, nested dataclasses included."""

from __future__ import annotations

import dataclasses
import tomllib
import typing
from pathlib import Path
from typing import Any, ClassVar, Protocol, runtime_checkable

from dcoach.errors import ConfigError


def config_to_dict(config: Any) -> dict[str, Any]:
    """A dataclass instance as a dict of plain values (tuples become lists in JSON)."""
    return dataclasses.asdict(config)


PLAIN_KINDS: dict[type, Any] = {
    bool: lambda value: isinstance(value, bool),
    int: lambda value: isinstance(value, int) and not isinstance(value, bool),
    float: lambda value: isinstance(value, (int, float)) and not isinstance(value, bool),
    str: lambda value: isinstance(value, str),
}
"""A plain field's type, and which values read back from a file are of it."""


@runtime_checkable
class LegacyDefaults(Protocol):
    """A configuration class whose files from before some of its fields existed meant other
    values than today's defaults by their absence (NetworkConfig, AgentConfig, TeacherConfig)."""

    LEGACY_DEFAULTS: ClassVar[dict[str, Any]]
    """Field name -> the value a file without it had."""


def legacy_of(cls: type) -> dict[str, Any]:
    """Field name -> the value a file written before that field of `cls` existed meant by lacking
    it (`LegacyDefaults`; none for a class that declares none)."""
    return cls.LEGACY_DEFAULTS if isinstance(cls, LegacyDefaults) else {}


def config_from_dict(cls: type, values: dict[str, Any]) -> Any:
    """An instance of dataclass `cls` from `config_to_dict`'s output.

    Missing fields take the value `cls.LEGACY_DEFAULTS` (`LegacyDefaults`) names for them (what files written before
    the field existed had), else their defaults; a field `cls` does not have raises ConfigError,
    naming it and the fields allowed (a file written by another version of the class), and so
    does a plain field (bool, int, float, str) given a value of another kind.
    """
    if not isinstance(values, dict):
        raise ConfigError(f"{cls.__name__} settings must be a mapping, got {type(values).__name__}")
    hints = typing.get_type_hints(cls)
    names = {field.name for field in dataclasses.fields(cls)}
    unknown = sorted(set(values) - names)
    if unknown:
        raise ConfigError(f"{cls.__name__} has no setting {', '.join(unknown)}; its settings are "
                          f"{', '.join(sorted(names))}")
    kwargs = {name: value for name, value in legacy_of(cls).items() if name not in values}
    for name, value in values.items():
        kind = hints[name]
        if kind in PLAIN_KINDS and not PLAIN_KINDS[kind](value):  # else a comparison in the class fails obscurely
            raise ConfigError(f"{cls.__name__}.{name} must be {'a' if kind is not int else 'an'} {kind.__name__}, "
                              f"got {value!r}")
        if dataclasses.is_dataclass(kind):
            value = config_from_dict(kind, value)
        elif typing.get_origin(kind) is tuple:
            value = tuple(value)
        kwargs[name] = value
    return cls(**kwargs)


def legacy_dict(cls: type, values: dict[str, Any]) -> dict[str, Any]:
    """`config_to_dict`'s output of a `cls` with each field `cls.LEGACY_DEFAULTS` names (and its nested
    configurations' too) at that value: what a file written before those fields existed meant."""
    legacy, hints = legacy_of(cls), typing.get_type_hints(cls)
    return {name: legacy[name] if name in legacy
            else legacy_dict(hints[name], value) if dataclasses.is_dataclass(hints[name]) and isinstance(value, dict)
            else value for name, value in values.items()}


def read_toml(path: str | Path, what: str, hint: str = "") -> dict[str, Any]:
    """The tables of TOML file `path`; a missing or malformed file raises ConfigError naming
    `what` it should have been (and `hint`, how to make one)."""
    path = Path(path)
    try:
        return tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{what} {path} does not exist{hint}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise ConfigError(f"{what} {path} is not valid TOML: {error}") from None
