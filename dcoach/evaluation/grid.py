"""A sweep's grid: the swept session options (`--grid OPTION=V,V,...`) and their points, each a
value for every swept option."""

from __future__ import annotations

import difflib
import itertools
from collections.abc import Iterable
from dataclasses import dataclass

from dcoach.errors import ConfigError


@dataclass(frozen=True)
class GridAxis:
    """One swept option: `--grid error-magnitude=0.1,0.3` sweeps --error-magnitude over 0.1 and 0.3."""

    option: str
    """The session option without its dashes ('error-magnitude')."""
    values: tuple[str, ...]

    @classmethod
    def parse(cls, text: str) -> "GridAxis":
        name, separator, values = text.partition("=")
        name = name.strip().lstrip("-")
        items = tuple(value.strip() for value in values.split(",") if value.strip())
        if not separator or not name or not items:
            raise ConfigError(f"--grid takes OPTION=VALUE,VALUE,... (e.g. error-magnitude=0.1,0.3), got {text!r}")
        if len(set(items)) != len(items):
            raise ConfigError(f"--grid {name}: a value appears twice in {values!r}")
        return cls(option=name, values=items)


@dataclass(frozen=True)
class Point:
    """One point of a grid: a value for each swept option."""

    values: tuple[tuple[str, str], ...]
    """(option, value) pairs, in the grid's order."""

    @property
    def options(self) -> list[str]:
        """The point's session options: ['--error-magnitude', '0.1', ...] (a boolean value 'true'
        or 'false' becomes --option / --no-option)."""
        options: list[str] = []
        for option, value in self.values:
            if value.lower() in ("true", "false"):
                options.append(f"--{option}" if value.lower() == "true" else f"--no-{option}")
            else:
                options += [f"--{option}", value]
        return options

    @property
    def label(self) -> str:
        """'error-magnitude=0.1 learning-rate=0.002' ('defaults' for the grid of no option)."""
        return " ".join(f"{option}={value}" for option, value in self.values) or "defaults"

    @property
    def folder(self) -> str:
        """The point's folder name under results/ and sessions/."""
        return ",".join(f"{option}={value}" for option, value in self.values).replace("/", "_") or "defaults"


def check_grid_options(axes: list[GridAxis], options: Iterable[str], task: str = "TASK") -> None:
    """Raise ConfigError for an axis that does not name one of the session `options` exactly
    (names without dashes): an abbreviation would sweep the right option under a wrong key."""
    options = sorted(set(options))
    for axis in axes:
        if axis.option not in options:
            close = difflib.get_close_matches(axis.option, options, n=3, cutoff=0.6)
            close = close or [option for option in options if option.startswith(axis.option)][:3]
            raise ConfigError(f"--grid {axis.option}: no session option has that name (give it in full, without "
                              "dashes" + (f"; did you mean {' or '.join(close)}?" if close else
                                         f"; python -m tasks.{task} --help lists them") + ")")


def grid_points(axes: list[GridAxis]) -> list[Point]:
    """Every combination of the axes' values (one point of no option without axes)."""
    names = [axis.option for axis in axes]
    if len(set(names)) != len(names):
        raise ConfigError(f"--grid names an option twice: {', '.join(names)}")
    return [Point(tuple(zip(names, combination))) for combination in itertools.product(*(a.values for a in axes))]


__all__ = ["GridAxis", "Point", "check_grid_options", "grid_points"]
