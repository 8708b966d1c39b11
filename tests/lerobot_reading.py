"""A dataset read back with LeRobot's own loader, in the separate environment whose Python
DCOACH_LEROBOT_PYTHON names (tests/lerobot_loader.py runs there); the tests that need it are
skipped without it."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

LOADER = Path(__file__).resolve().parent / "lerobot_loader.py"

needs_lerobot = pytest.mark.skipif(
    not os.environ.get("DCOACH_LEROBOT_PYTHON"),
    reason="LeRobot's loader does not fit the locked set (lerobot-dataset 0.4.4 pins opencv < 4.13, numpy < 2.3, "
           "packaging < 26): set DCOACH_LEROBOT_PYTHON to a Python that has it (docs/teaching.md)")


def read_with_lerobot(dataset: Path, scratch: Path) -> dict[str, np.ndarray]:
    """What LeRobot's LeRobotDataset gives for every frame of `dataset`, as arrays by key (images
    (N, C, H, W) in [0, 1]), and its metadata as 'meta.*'; `scratch`: a folder for the arrays."""
    out = scratch / "loaded.npz"
    subprocess.run([os.environ["DCOACH_LEROBOT_PYTHON"], str(LOADER), str(dataset), str(out)], check=True,
                   cwd=scratch, capture_output=True)
    with np.load(out) as loaded:
        return {name: loaded[name] for name in loaded.files}
