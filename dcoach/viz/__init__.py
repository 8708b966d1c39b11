"""rerun recordings and live viewing of teaching sessions, and the keyboard teacher's window.

The only code that imports rerun (and pygame), and only when a recording (a window) is asked
for: importing this package imports neither.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

from dcoach.viz.target import LOOPBACK, RERUN_TARGETS, RerunTarget, parse_rerun_target

if TYPE_CHECKING:
    from dcoach.session.keys import FrontEnd, KeyMap
    from dcoach.viz.recorder import SessionRecorder

KEYBOARD_MODES = ("auto", "window", "terminal")
"""Front ends of the keyboard teacher."""


def display_set() -> bool:
    """Whether a window can open here: a display is set, or SDL draws offscreen (SDL_VIDEODRIVER=dummy)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
                or os.environ.get("SDL_VIDEODRIVER") == "dummy")


def open_recorder(target: RerunTarget, env, **config) -> "SessionRecorder":
    """A SessionRecorder for `env` writing to `target` (imports rerun now)."""
    from dcoach.viz.recorder import RecorderConfig, SessionRecorder
    return SessionRecorder(target, env, RecorderConfig(**config))


def open_front_end(mode: str, env, key_map: "KeyMap") -> "FrontEnd":
    """The keyboard teacher's front end: 'window' (pygame), 'terminal' (stdin in raw mode), or
    'auto': a window where a display is set and one opens, else the terminal."""
    import sys

    from dcoach.errors import ConfigError
    if mode not in KEYBOARD_MODES:
        raise ConfigError(f"unknown keyboard mode {mode!r}; allowed: {', '.join(KEYBOARD_MODES)}")
    from dcoach.session.contract import action_names
    names = action_names(env)
    if names:  # the legend says 'up +gas -brake' rather than 'up +y -z'
        key_map = key_map.named(names)
    if mode == "window" or (mode == "auto" and display_set()):
        from dcoach.viz.window import WindowFrontEnd
        try:
            return WindowFrontEnd(env, key_map)
        except ConfigError:
            if mode == "window":
                raise
    if not sys.stdin.isatty():
        raise ConfigError("--teacher keyboard needs a window (no display could be opened) or a terminal "
                          "(standard input is not one): run it in a terminal, or where a display is set")
    from dcoach.session.terminal import TerminalFrontEnd
    return TerminalFrontEnd(key_map)


__all__ = ["display_set", "LOOPBACK", "RERUN_TARGETS", "RerunTarget", "parse_rerun_target", "open_recorder", "KEYBOARD_MODES",
           "open_front_end"]
