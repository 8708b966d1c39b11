"""The emulated arm (`python -m tasks.emulate`) in a process of its own, for the tests that teach
with --backend real: its servos on a pty, its camera an MJPEG stream on loopback."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class EmulatedArm:
    process: subprocess.Popen
    port: str
    """The pty to give --port."""
    camera: str
    """The stream URL to give --camera."""

    def options(self) -> list[str]:
        """What a teaching command needs to teach on it."""
        return ["--backend", "real", "--port", self.port, "--camera", self.camera]


@contextlib.contextmanager
def emulated_arm(*options: str) -> Iterator[EmulatedArm]:
    """Start `python -m tasks.emulate OPTIONS`, yield it once it has said where its devices are,
    and end it with Ctrl-C (SIGINT) when done; AssertionError if it does not exit with status 0."""
    env = dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT))
    process = subprocess.Popen([sys.executable, "-m", "tasks.emulate", *options], cwd=ROOT, env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        banner = process.stdout.readline()
        port, camera = banner.split("servos on ")[1].split(", camera at ")
        yield EmulatedArm(process, port, camera.strip())
    finally:
        process.send_signal(signal.SIGINT)
        process.wait(timeout=30)
    assert process.returncode == 0, process.stderr.read()
