"""The task registry, gymnasium's conventions on the registered envs, dm_control loading the
scenes, and the package installed as a user installs it."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from dcoach.arm.model import ARM_PREFIX, ASSETS_DIR, EE_SITE, MOUNT_SITE, load_scene
from dcoach.errors import ConfigError
from dcoach.session.contract import TeachableEnv
from dcoach.registry import TASKS, task_spec

ROOT = Path(__file__).resolve().parents[1]


def test_every_task_is_registered_with_gymnasium_with_its_time_limit_and_render_rate():
    rates = {"reacher": (300, 10.0), "pusher": (300, 10.0), "car_racing": (1000, 50),  # 30 s at 10 Hz, 20 s at 50
             "duckie": (1000, 30)}
    assert set(rates) == set(TASKS)
    for spec in TASKS.values():
        steps, hz = rates[spec.name]
        registered = gym.spec(spec.env_id)
        assert registered.max_episode_steps == spec.max_episode_steps == steps
        env = gym.make(spec.env_id)
        assert env.metadata["render_fps"] == hz and "rgb_array" in env.metadata["render_modes"]
        assert isinstance(env.unwrapped, TeachableEnv) and env.unwrapped.control_period == pytest.approx(1 / hz)
        env.close()


def test_an_unknown_task_names_the_tasks_there_are():
    with pytest.raises(ConfigError, match="unknown task 'stacker'; allowed: reacher, pusher"):
        task_spec("stacker")


def test_a_task_spec_says_its_metric_and_its_own_defaults():
    assert task_spec("reacher").metric == task_spec("pusher").metric == "cost"
    car = task_spec("car_racing")
    assert car.metric == "return" and car.higher_is_better and car.backends == ("sim",)
    assert car.teachers == ("sim", "keyboard", "policy") and car.key_map == "car_racing" and car.make_task is None
    assert car.option_defaults["AgentConfig.error_magnitude"] == 1.0
    assert task_spec("pusher").option_defaults["AgentConfig.error_magnitude"] == 0.1
    assert task_spec("pusher").episodic_success and not task_spec("reacher").episodic_success
    assert task_spec("reacher").make_task(task_spec("reacher").task_config()).name == "reacher"


def test_gymnasium_adds_its_wrappers_for_rgb_array_list_and_human(monkeypatch):
    env = gym.make("dcoach/Reacher-v0", render_mode="rgb_array_list")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    frames = env.render()
    assert len(frames) == 2 and frames[0].shape == (480, 640, 3)  # the reset's frame and the step's
    env.close()
    # pygame's window, headless; set for this test alone, not for the tests the process runs after it
    monkeypatch.setenv("SDL_VIDEODRIVER", os.environ.get("SDL_VIDEODRIVER", "dummy"))
    with pytest.warns(UserWarning, match="HumanRendering wrapper is being applied"):
        env = gym.make("dcoach/Reacher-v0", render_mode="human")
    assert isinstance(env, gym.wrappers.HumanRendering)
    env.reset(seed=0)
    env.step(np.zeros(2, dtype=np.float32))
    env.close()


def test_make_vec_steps_several_reachers():
    envs = gym.make_vec("dcoach/Reacher-v0", num_envs=2, vectorization_mode="sync")
    observations, infos = envs.reset(seed=[0, 1])
    assert observations.shape == (2, 64, 64, 3) and infos["cost"].shape == (2,)
    observations, rewards, terminated, truncated, infos = envs.step(np.zeros((2, 2), dtype=np.float32))
    assert rewards.shape == (2,) and np.all(rewards <= 0) and not np.any(terminated)
    envs.close()


def test_the_scenes_load_with_dm_control_and_the_arm_attaches_at_its_mount_site():
    from dm_control import mjcf
    for scene in ("reacher.xml", "pusher.xml"):
        arena = mjcf.from_path(str(ASSETS_DIR / scene))
        arm = mjcf.from_path(str(ASSETS_DIR / "arm3dof.xml"))
        arena.find("site", MOUNT_SITE).attach(arm)
        physics = mjcf.Physics.from_mjcf_model(arena)
        ours = load_scene(scene)
        physics.named.data.qpos[["arm3dof/base_yaw", "arm3dof/shoulder", "arm3dof/elbow"]] = ours.home_q
        physics.forward()
        data = mujoco.MjData(ours.model)
        data.qpos[[ours.model.joint(ARM_PREFIX + n).qposadr[0] for n in ("base_yaw", "shoulder", "elbow")]] = ours.home_q
        mujoco.mj_forward(ours.model, data)
        np.testing.assert_allclose(physics.named.data.site_xpos["arm3dof/" + EE_SITE], data.site(ARM_PREFIX + EE_SITE).xpos,
                                   atol=1e-9)


def test_the_package_installed_as_a_user_installs_it_teaches_from_another_folder(tmp_path):
    """pip install . (not editable) into a fresh virtual environment, then a tiny reacher session
    run from a folder outside the checkout: the scenes, key maps and calibration come with it."""
    site = Path(next(p for p in sys.path if p.endswith("site-packages")))
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    venv_site = next((venv / "lib").glob("python3*/site-packages"))
    # The dependencies are the suite's own (no download); the project itself is installed anew.
    (venv_site / "dependencies.pth").write_text(f"{site}\n")
    source = tmp_path / "source"
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(".venv*", ".git", "__pycache__", "*.egg-info",
                                                               "build", "runs"))
    install = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
                              "--no-index", "--target", str(venv_site), str(source)], capture_output=True, text=True)
    assert install.returncode == 0, install.stderr
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH",)}
    result = subprocess.run([str(python), "-m", "tasks.reacher", "--teacher", "sim", "--minutes", "0.02", "--quiet",
                             "--out", "run"], cwd=elsewhere, env=dict(env, MUJOCO_GL="egl"), capture_output=True,
                            text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert (elsewhere / "run" / "policy.pt").is_file()
    where = subprocess.run([str(python), "-c", "import dcoach.arm.model as m; print(m.ASSETS_DIR)"], cwd=elsewhere,
                           env=env, capture_output=True, text=True)
    assert where.stdout.strip().startswith(str(venv_site)), where.stdout  # the installed copy, not the checkout
