"""The keyboard teacher's terminal front end: keys read in raw mode, a one-line status.

For a remote shell where no window can open; the rerun viewer then shows the images.
"""

from __future__ import annotations

import os
import select
import sys
import termios
import time
import tty
from typing import TextIO

from dcoach.session.controls import LoopStatus
from dcoach.session.keys import COMMAND_HELP, KeyEvent, KeyMap, status_line
from dcoach.session.loop import StepEvent

ESCAPE_SEQUENCES = {b"[A": "up", b"[B": "down", b"[C": "right", b"[D": "left",
                    b"OA": "up", b"OB": "down", b"OC": "right", b"OD": "left"}
"""Arrow keys after ESC, in normal (CSI) and application (SS3) cursor mode."""


class KeyDecoder:
    """Bytes from a terminal -> key names, across reads that may split an escape sequence."""

    def __init__(self) -> None:
        self._pending = b""

    def feed(self, data: bytes) -> list[str]:
        data = self._pending + data
        self._pending = b""
        keys: list[str] = []
        i = 0
        while i < len(data):
            byte = data[i:i + 1]
            if byte == b"\x1b":
                if i + 1 == len(data) or (data[i + 1:i + 2] in (b"[", b"O") and i + 2 == len(data)):
                    self._pending = data[i:]  # the rest of the sequence is still on its way
                    break
                sequence = data[i + 1:i + 3]
                if sequence in ESCAPE_SEQUENCES:
                    keys.append(ESCAPE_SEQUENCES[sequence])
                    i += 3
                    continue
                if data[i + 1:i + 2] == b"[":  # another CSI sequence (F-keys, Home...): skip it whole
                    end = i + 2
                    while end < len(data) and not 0x40 <= data[end] <= 0x7E:
                        end += 1
                    i = end + 1
                    continue
                keys.append("escape")
                i += 1
                continue
            if byte == b" ":
                keys.append("space")
            elif byte.isascii() and byte.decode().isprintable():
                keys.append(byte.decode().lower())
            i += 1
        return keys

    @property
    def waiting(self) -> bool:
        """Whether the start of an escape sequence waits for the rest."""
        return bool(self._pending)

    def flush(self) -> list[str]:
        """A lone ESC with nothing after it was the Escape key."""
        pending, self._pending = self._pending, b""
        return ["escape"] if pending == b"\x1b" else []


class TerminalFrontEnd:
    """Reads keys from a terminal in cbreak mode (no echo, no line buffering; Ctrl-C still stops
    the session) and keeps a one-line status on it. The terminal is restored on close."""

    hold_seconds = 0.15
    """A terminal reports no key releases: a key counts as held this long after its last
    (auto-repeated) press, longer than the repeat interval (about 33 ms)."""

    def __init__(self, key_map: KeyMap, input_fd: int | None = None, output: TextIO | None = None,
                 refresh_seconds: float = 0.1):
        self.input_fd = sys.stdin.fileno() if input_fd is None else input_fd
        self.output = sys.stdout if output is None else output
        self.refresh_seconds = refresh_seconds
        self.decoder = KeyDecoder()
        self._saved = termios.tcgetattr(self.input_fd)
        tty.setcbreak(self.input_fd)
        self._last_show = 0.0
        self._last_escape_at: float | None = None
        self.output.write(f"keyboard teacher: {key_map.describe()}\n{COMMAND_HELP}\n")
        self.output.flush()

    def read_events(self) -> list[KeyEvent]:
        keys: list[str] = []
        while select.select([self.input_fd], [], [], 0)[0]:
            data = os.read(self.input_fd, 1024)
            if not data:
                break
            keys += self.decoder.feed(data)
        now = time.monotonic()
        if self.decoder.waiting:
            if self._last_escape_at is None:
                self._last_escape_at = now
            elif now - self._last_escape_at > 0.05:
                keys += self.decoder.flush()
        if not self.decoder.waiting:
            self._last_escape_at = None
        return [KeyEvent(key, True, now) for key in keys]

    def show(self, status: LoopStatus) -> None:
        now = time.monotonic()
        if now - self._last_show < self.refresh_seconds and not status.paused:
            return
        self._last_show = now
        self.output.write("\r\x1b[K" + status_line(status))
        self.output.flush()

    def on_step(self, event: StepEvent) -> None:
        pass

    def close(self) -> None:
        if self._saved is None:
            return
        termios.tcsetattr(self.input_fd, termios.TCSADRAIN, self._saved)
        self._saved = None
        self.output.write("\n")
        self.output.flush()
