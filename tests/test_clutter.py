"""The cluttered scene (`--scene cluttered`) on the real MuJoCo model: reproducible, moving, varied,
and the plain scene's task, cost and teacher underneath."""

import json
import subprocess

import numpy as np
import pytest

from benchmarks.scene_errors import scene_errors
from commands import run_here
from dcoach import AgentConfig, DCoachAgent, save_policy
from dcoach.arm.clutter import DISTRACTOR_RADIUS, LOOKS, distractor_name
from dcoach.arm.cost import image_distance_cost
from dcoach.arm.env import EnvConfig
from dcoach.arm.model import OBJECT_BODY
from dcoach.arm.sim import SimBackend
from dcoach.arm.suite import pushing as pusher, reaching as reacher
from dcoach.errors import ConfigError

CLUTTERED = EnvConfig(scene="cluttered")
TASKS = {"reacher": reacher.make_env, "pusher": pusher.make_env}


def wandering_actions(steps: int, seed: int = 0) -> np.ndarray:
    """A smooth random walk of actions (steps, 2) in [-1, 1]."""
    rng = np.random.default_rng(seed)
    return np.clip(np.cumsum(rng.normal(0.0, 0.15, (steps, 2)), axis=0), -1, 1).astype(np.float32)


def shown_distractors(env) -> list[int]:
    return [index for index, distractor in enumerate(env.clutter.distractors) if distractor.path is not None]


def test_the_same_seed_gives_the_same_cluttered_episodes():
    actions = wandering_actions(15)
    runs = []
    for _ in range(2):
        env = reacher.make_env(CLUTTERED, render_mode="rgb_array")
        frames = []
        for seed in (3, None):  # a seeded episode, then one that continues the generators
            observation, _ = env.reset(seed=seed)
            frames.append(observation)
            for action in actions:
                frames.append(env.step(action)[0])
        frames.append(env.render())
        env.close()
        runs.append(frames)
    for first, second in zip(*runs):
        np.testing.assert_array_equal(first, second)
    assert not np.array_equal(runs[0][0], runs[0][len(actions) + 1])  # the two episodes look different


def test_the_distractors_move_and_the_image_changes_where_they_are_and_only_there():
    # The pusher held at home: its puck rests and its arm is still, so only the distractors move.
    env = pusher.make_env(CLUTTERED, render_mode="rgb_array")
    _, info = env.reset(seed=5)
    home = env.home_action
    for _ in range(5):
        env.step(home)
    shown = shown_distractors(env)
    assert len(shown) in (2, 3)
    before = {i: env.backend.body_position(distractor_name(i)) for i in shown}
    frame_before = env.render().astype(int)
    for _ in range(10):
        env.step(home)
    after = {i: env.backend.body_position(distractor_name(i)) for i in shown}
    # The puck settles by a hair, which shades a few of its pixels by a level: changes are larger ones.
    changed = np.abs(env.render().astype(int) - frame_before).max(axis=2) > 8
    camera = env.backend.camera
    # The farthest a distractor's footprint reaches from its centre, in the full frame [px].
    reach = 1.5 * DISTRACTOR_RADIUS[1] * camera.focal_px[0] / camera.position[2] + 3
    rows, columns = np.mgrid[:changed.shape[0], :changed.shape[1]]
    near_any = np.zeros_like(changed)
    for index in shown:
        assert np.linalg.norm(after[index][:2] - before[index][:2]) > 0.01  # at least 1.5 cm/s over 1 s
        assert before[index][2] == after[index][2] < 0.005  # flat on the table, below the task's objects
        for position in (before[index], after[index]):
            u, v = camera.project(position)
            near = (columns - u) ** 2 + (rows - v) ** 2 < reach ** 2
            near_any |= near
        u, v = camera.project(after[index])
        assert changed[(columns - u) ** 2 + (rows - v) ** 2 < (0.5 * reach) ** 2].mean() > 0.2
    assert changed.any() and not changed[~near_any].any()
    env.close()


def test_episodes_differ_in_the_table_the_light_and_the_camera():
    env = reacher.make_env(CLUTTERED, render_mode="rgb_array")
    looks = []
    for seed in (0, 1):
        env.reset(seed=seed)
        model = env.backend.model
        frame = env.render()
        # The frame's left and right strips show only the table beside the workspace.
        background = np.concatenate([frame[:, :60], frame[:, -60:]], axis=1).reshape(-1, 3).astype(float)
        looks.append((background.mean(axis=0), model.light_diffuse.copy(), model.vis.headlight.ambient.copy(),
                      env.backend.camera.position))
    (colour0, light0, head0, camera0), (colour1, light1, head1, camera1) = looks
    assert np.abs(colour0 - colour1).max() > 10  # of 255
    assert not np.allclose(light0, light1) and not np.allclose(head0, head1)
    shift = np.linalg.norm(camera0 - camera1)
    assert 0 < shift < 0.011  # a few millimetres
    env.close()


@pytest.mark.parametrize("task", sorted(TASKS))
def test_the_task_under_a_seed_is_the_plain_scenes(task):
    """The same actions from the same seed: the same objects, arm and teacher in both scenes (the
    clutter has a generator of its own and touches nothing the physics sees)."""
    actions = wandering_actions(40, seed=1)
    traces = {}
    for scene in ("plain", "cluttered"):
        env = TASKS[task](EnvConfig(scene=scene))
        trace = []
        for seed in (11, None):
            _, info = env.reset(seed=seed)
            trace.append((env.backend.body_position(OBJECT_BODY), info["teacher_action"]))
            for action in actions:
                _, _, terminated, _, info = env.step(action)
                trace.append((env.backend.body_position(OBJECT_BODY), env.backend.joint_positions(),
                              info["teacher_action"]))
                if terminated:
                    break
        traces[scene] = trace
        env.close()
    assert len(traces["plain"]) == len(traces["cluttered"])
    for plain, cluttered in zip(traces["plain"], traces["cluttered"]):
        for a, b in zip(plain, cluttered):
            np.testing.assert_array_equal(a, b)


def test_the_cost_and_the_teacher_are_the_plain_scenes_for_the_same_state_and_follow_the_rendered_camera():
    cluttered = reacher.make_env(CLUTTERED, render_mode="rgb_array")
    plain = reacher.make_env(render_mode="rgb_array")
    for env in (cluttered, plain):
        env.reset(seed=2)
    # Both at the same state: the plain env's data copied into the cluttered one's shared fields.
    cluttered.backend.data.qpos[:] = plain.backend.data.qpos
    object_mocap = plain.backend.model.body(OBJECT_BODY).mocapid[0]
    cluttered.backend.data.mocap_pos[object_mocap] = plain.backend.data.mocap_pos[object_mocap]
    cluttered.backend.forward()
    clutter_info, plain_info = cluttered._info(), plain._info()
    np.testing.assert_array_equal(clutter_info["teacher_action"], plain_info["teacher_action"])
    # The cost is measured through the jittered camera, which differs from the scene's by a few mm
    # and 0.3 deg: over the image's 800 px diagonal, a few px at most (about 2e-3 measured, 0.5e-3 typical).
    camera = cluttered.backend.camera
    assert clutter_info["cost"] == image_distance_cost(camera.project(cluttered.backend.ee_position()),
                                                       camera.project(cluttered.backend.body_position(OBJECT_BODY)),
                                                       camera.width, camera.height)
    assert clutter_info["cost"] == pytest.approx(plain_info["cost"], abs=5e-3)
    # And that camera is the one that renders: the red disc's top is where it projects the disc.
    frame = cluttered.render().astype(int)
    red = (frame[..., 0] > 150) & (frame[..., 1] < 80) & (frame[..., 2] < 80)
    rows, columns = np.nonzero(red)
    assert len(rows) > 300  # the disc in full view, not under the arm
    seen = np.array([columns.mean() + 0.5, rows.mean() + 0.5])
    top = cluttered.backend.body_position(OBJECT_BODY) + [0, 0, cluttered.backend.model.geom(OBJECT_BODY).size[1]]
    predicted = cluttered.backend.camera.project(top)
    nominal = plain.backend.camera.project(top)
    assert np.linalg.norm(seen - predicted) < 1.0
    assert np.linalg.norm(seen - predicted) < np.linalg.norm(seen - nominal)  # the jitter is seen
    cluttered.close()
    plain.close()


def test_an_unknown_scene_names_the_scenes_there_are():
    with pytest.raises(ConfigError, match="unknown scene 'foggy'; allowed: plain, cluttered"):
        EnvConfig(scene="foggy")


def test_a_real_arm_refuses_the_cluttered_scene(capsys):
    class Unsimulated(SimBackend):
        simulated = False  # stands for a real arm: its world is not ours to clutter

    with pytest.raises(ConfigError, match="simulation only"):
        reacher.make_env(CLUTTERED, backend=lambda scene, ee_height: Unsimulated(scene))
    result = command(capsys, "reacher", "--teacher", "sim", "--scene", "cluttered", "--backend", "real",
                     "--camera", "0")
    assert result.returncode == 2 and "exists in simulation only" in result.stderr  # before opening any device


def command(capsys, task: str, *args: str) -> subprocess.CompletedProcess:
    """python -m tasks.TASK ARGS run in this process: its exit status, standard output and error."""
    return run_here(capsys, f"tasks.{task}", args)


def test_a_bad_scene_option_exits_2_naming_the_scenes(capsys):
    result = command(capsys, "pusher", "--teacher", "sim", "--scene", "foggy")
    assert result.returncode == 2
    assert "--scene: invalid choice: 'foggy' (choose from 'plain', 'cluttered')" in result.stderr


@pytest.mark.parametrize("task", sorted(TASKS))
def test_both_tasks_teach_in_the_cluttered_scene(task, tmp_path, capsys):
    result = command(capsys, task, "--teacher", "sim", "--scene", "cluttered", "--minutes", "0.05", "--quiet",
                     "--torch-threads", "1", "--session", str(tmp_path / "session"))
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / "session" / "summary.json").read_text())
    assert summary["task"] == task and summary["steps"] == 30 and summary["teacher_cost"] is not None
    manifest = json.loads((tmp_path / "session" / "session.json").read_text())
    assert manifest["settings"]["env"]["scene"] == "cluttered"  # a resumed session keeps its scene


def test_scene_errors_measure_each_new_scene_and_repeat_under_their_seeds(tmp_path):
    save_policy(tmp_path / "policy.pt", DCoachAgent((64, 64, 3), 2, AgentConfig(), seed=1).network, "reacher")
    errors, looks = scene_errors(tmp_path / "policy.pt", scenes=4, steps=2)
    assert errors.shape == (4,) and np.all(np.isfinite(errors)) and np.all(errors > 0)
    assert len(set(errors.round(6))) == 4  # each episode a scene of its own
    assert set(looks) <= set(LOOKS)
    again, looks_again = scene_errors(tmp_path / "policy.pt", scenes=4, steps=2)
    np.testing.assert_array_equal(errors, again)
    assert looks == looks_again
    save_policy(tmp_path / "c.pt", DCoachAgent((64, 64, 3), 2, AgentConfig(variant="C"), seed=1).network, "reacher",
                metadata={"variant": "C"})
    with pytest.raises(ConfigError, match="variant A or B"):
        scene_errors(tmp_path / "c.pt", scenes=1, steps=1)


def test_scene_errors_measure_the_policy_s_own_task_and_refuse_one_without_clutter(tmp_path):
    save_policy(tmp_path / "pusher.pt", DCoachAgent((64, 64, 3), 2, AgentConfig(), seed=1).network, "pusher")
    errors, looks = scene_errors(tmp_path / "pusher.pt", scenes=2, steps=1)
    assert errors.shape == (2,) and len(looks) == 2
    reacher_policy = tmp_path / "reacher.pt"
    save_policy(reacher_policy, DCoachAgent((64, 64, 3), 2, AgentConfig(), seed=1).network, "reacher")
    assert not np.allclose(errors, scene_errors(reacher_policy, scenes=2, steps=1)[0])  # the puck is in view
    save_policy(tmp_path / "car.pt", DCoachAgent((64, 64, 1), 3, AgentConfig(), seed=1).network, "car_racing")
    with pytest.raises(ConfigError, match="no cluttered scene"):
        scene_errors(tmp_path / "car.pt", scenes=1, steps=1)
