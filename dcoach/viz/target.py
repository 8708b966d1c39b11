"""Where a rerun recording goes, as given on the command line (pure Python: no rerun import)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from dcoach.errors import ConfigError

RERUN_TARGETS = ("save:PATH.rrd", "spawn", "serve")


@dataclass(frozen=True)
class RerunTarget:
    """A recording's sink: a file, a local viewer, or a web viewer served from this machine."""

    kind: str
    """'save', 'spawn' or 'serve'."""
    path: Path | None = None
    """The .rrd file, for 'save'."""


def parse_rerun_target(text: str) -> RerunTarget:
    """'save:PATH.rrd' | 'spawn' | 'serve' -> a RerunTarget; anything else raises ConfigError."""
    if text in ("spawn", "serve"):
        return RerunTarget(kind=text)
    if text.startswith("save:") and len(text) > len("save:"):
        path = Path(text[len("save:"):])
        if path.suffix != ".rrd":
            raise ConfigError(f"--rerun save: needs a file ending in .rrd, got {path}")
        return RerunTarget(kind="save", path=path)
    raise ConfigError(f"unknown --rerun target {text!r}; allowed: {', '.join(RERUN_TARGETS)}")
