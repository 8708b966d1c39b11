"""rerun recordings and live viewing of teaching sessions.

The only code that imports rerun, and only when a recording is asked for: importing this package
imports no rerun module.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from dcoach.viz.target import RERUN_TARGETS, RerunTarget, parse_rerun_target

if TYPE_CHECKING:
    from dcoach.viz.recorder import SessionRecorder


def open_recorder(target: RerunTarget, env, **config) -> "SessionRecorder":
    """A SessionRecorder for `env` writing to `target` (imports rerun now)."""
    from dcoach.viz.recorder import RecorderConfig, SessionRecorder
    return SessionRecorder(target, env, RecorderConfig(**config))


__all__ = ["RERUN_TARGETS", "RerunTarget", "parse_rerun_target", "open_recorder"]
