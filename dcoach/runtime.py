"""The process settings the testbed needs, set before MuJoCo and PyTorch are imported.

Each is a default: a value already in the environment is kept.
"""

from __future__ import annotations

import os

ENVIRONMENT_DEFAULTS = {
    # Offscreen rendering without a display (EGL on Mesa).
    "MUJOCO_GL": "egl",
    # Mesa's software rasteriser renders on the calling thread: its worker threads would compete
    # with PyTorch's for the cores between frames (a 64x64 reconstruction right after a 640x480
    # render took 3.0 ms with them, 0.8 ms without).
    "LP_NUM_THREADS": "0",
    # pygame (Car Racing's drawing, the keyboard window) prints a banner on import otherwise.
    "PYGAME_HIDE_SUPPORT_PROMPT": "1",
}
# SDL_VIDEODRIVER is left alone: Car Racing draws its state pixels on off-screen surfaces, which
# need no video driver, and `dummy` would make the keyboard teacher's --keyboard auto open an
# invisible window instead of using the terminal on a machine without a display.
# OpenMP's wait policy is left to libgomp: PyTorch runs one thread per session by default
# (SessionConfig.torch_threads), where it does not matter, and with 2 threads a passive wait made
# a quiet session 43% slower (docs/results.md, "Sessions under load").


def set_environment_defaults() -> None:
    """Put ENVIRONMENT_DEFAULTS into os.environ where unset (call before mujoco or torch is imported)."""
    for name, value in ENVIRONMENT_DEFAULTS.items():
        os.environ.setdefault(name, value)
