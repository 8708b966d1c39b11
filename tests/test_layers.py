"""The layering that imports show: the environments load no learner."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("module", ["dcoach.arm", "dcoach.arm.env", "dcoach.arm.emulator", "dcoach.arm.real",
                                    "dcoach.arm.dynamixel.driver", "dcoach.duckie", "dcoach.registry"])
def test_an_environment_loads_no_torch(module):
    code = f"import sys, {module}; print('torch' in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                            env=dict(os.environ, PYTHONPATH=str(ROOT), MUJOCO_GL="egl"))
    assert result.stdout.strip() == "False", result.stdout + result.stderr


LEARNER = ["dcoach.agent", "dcoach.learners", "dcoach.coach", "dcoach.bd_coach", "dcoach.clic", "dcoach.teachers",
           "dcoach.teacher_noise", "dcoach.buffer", "dcoach.networks", "dcoach.checkpoint", "dcoach.policy_teacher"]
"""The learner's modules. The environments (dcoach.arm, dcoach.car, dcoach.duckie, the lane task's
MuJoCo scene among them) sit above it and may use the simulator; the learner may not."""


def test_the_learner_loads_no_simulator_ik_viewer_or_device_library():
    code = (f"import sys, {', '.join(LEARNER)}; "
            "print([m for m in ('mujoco', 'mink', 'rerun', 'serial', 'pygame') if m in sys.modules])")
    result = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                            env=dict(os.environ, PYTHONPATH=str(ROOT), MUJOCO_GL="egl"))
    assert result.stdout.strip() == "[]", result.stdout + result.stderr


def test_the_package_facade_still_gives_the_learner():
    import dcoach
    from dcoach.agent import DCoachAgent
    assert dcoach.DCoachAgent is DCoachAgent and "load_policy" in dir(dcoach)
    with pytest.raises(AttributeError, match="no attribute 'Nonsense'"):
        dcoach.Nonsense  # noqa: B018
