"""mink IK on the real arm model: reaches reachable targets, never leaves the joint limits."""

import mujoco
import numpy as np

from dcoach.arm import JOINT_NAMES, ArmIK, IKConfig, load_scene
from dcoach.arm.workspace import Workspace


def test_ik_reaches_workspace_targets_within_a_few_millimetres():
    scene = load_scene("reacher.xml")
    workspace = Workspace.from_model(scene.model, height=0.03)
    ik = ArmIK(scene.arm_model, scene.home_q)
    rng = np.random.default_rng(0)
    for action in rng.uniform(-1, 1, size=(25, 2)):
        target = scene.world_to_arm(workspace.action_to_point(action))
        for _ in range(15):
            ik.solve(target, period=0.1)
        # Check with an independent forward kinematics of the arm model.
        data = mujoco.MjData(scene.arm_model)
        data.qpos[:] = ik.q
        mujoco.mj_kinematics(scene.arm_model, data)
        assert np.linalg.norm(data.site("ee").xpos - target) < 0.003


def test_ik_stays_inside_joint_limits_and_speed_limits_even_for_unreachable_targets():
    scene = load_scene("reacher.xml")
    config = IKConfig()
    ik = ArmIK(scene.arm_model, scene.home_q, config)
    low, high = scene.arm_model.jnt_range[:, 0], scene.arm_model.jnt_range[:, 1]
    rng = np.random.default_rng(1)
    previous = ik.q
    for target in rng.uniform(-0.6, 0.6, size=(200, 3)):
        q = ik.solve(target, period=0.1)
        assert np.all(q >= low) and np.all(q <= high)
        assert np.all(np.abs(q - previous) <= config.max_joint_speed * 0.1 + 1e-6)
        previous = q
    assert len(JOINT_NAMES) == scene.arm_model.njnt == 3
