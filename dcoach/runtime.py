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
    # OpenMP workers that wait by sleeping, not spinning: spinning workers beside other busy
    # processes took 80% of a session's time (docs/results.md, "Sessions under load").
    "OMP_WAIT_POLICY": "PASSIVE",
}


def set_environment_defaults() -> None:
    """Put ENVIRONMENT_DEFAULTS into os.environ where unset (call before mujoco or torch is imported)."""
    for name, value in ENVIRONMENT_DEFAULTS.items():
        os.environ.setdefault(name, value)
