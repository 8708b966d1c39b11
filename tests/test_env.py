"""Contract tests of the arm environment on the real MuJoCo model."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import tasks  # noqa: F401  (registers the envs)
from dcoach import ActionError
from dcoach.arm.suite import pushing as pusher, reaching as reacher

TASKS = {"reacher": reacher.make_env, "pusher": pusher.make_env}


@pytest.fixture(scope="module", params=sorted(TASKS))
def env(request):
    """Each task's environment: the contract tests below run on every task."""
    environment = TASKS[request.param](render_mode="rgb_array")
    yield environment
    environment.close()


@pytest.fixture(scope="module")
def reacher_env():
    environment = reacher.make_env(render_mode="rgb_array")
    yield environment
    environment.close()


@pytest.mark.parametrize("env_id", ["dcoach/Reacher-v0", "dcoach/Pusher-v0"])
def test_registered_env_passes_gymnasium_checker(env_id):
    environment = gym.make(env_id)
    check_env(environment.unwrapped, skip_render_check=True)
    assert environment.observation_space == gym.spaces.Box(0, 255, (64, 64, 3), np.uint8)
    assert environment.action_space == gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
    environment.close()


def test_same_seed_same_episode(env):
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, size=(20, 2)).astype(np.float32)
    runs = []
    for _ in range(2):
        observation, info = env.reset(seed=7)
        frames, costs = [observation], [info["cost"]]
        for action in actions:
            observation, _, _, _, info = env.step(action)
            frames.append(observation)
            costs.append(info["cost"])
        runs.append((np.stack(frames), costs))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    assert runs[0][1] == runs[1][1]
    other = env.reset(seed=8)[1]["object_px"]
    assert not np.allclose(other, env.reset(seed=7)[1]["object_px"])


def test_values_are_finite_and_the_cost_lies_in_0_1(env):
    observation, info = env.reset(seed=1)
    rng = np.random.default_rng(1)
    for _ in range(50):
        observation, reward, terminated, truncated, info = env.step(rng.uniform(-1.5, 1.5, 2).astype(np.float32))
        assert observation.dtype == np.uint8 and observation.shape == (64, 64, 3)
        assert 0.0 <= info["cost"] <= 1.0 and reward == -info["cost"]
        assert np.all(np.isfinite(info["teacher_action"])) and np.all(np.abs(info["teacher_action"]) <= 1)
        if terminated or truncated:
            observation, info = env.reset(seed=2)


def test_episodes_last_30_simulated_seconds_at_10_hz(reacher_env):
    env = reacher_env
    env.reset(seed=0)
    steps = 0
    truncated = False
    while not truncated:
        _, _, _, truncated, _ = env.step(np.zeros(2, np.float32))
        steps += 1
    assert steps == 300
    assert env.backend.time == pytest.approx(30.0)


@pytest.mark.parametrize("bad", [[np.nan, 0.0], [0.0, np.inf], [0.1, 0.2, 0.3]])
def test_malformed_actions_raise_a_clear_error(env, bad):
    env.reset(seed=0)
    with pytest.raises(ActionError, match="action must"):
        env.step(np.array(bad, dtype=np.float32))


def test_out_of_range_actions_are_clipped(reacher_env):
    env = reacher_env
    env.reset(seed=0)
    for _ in range(30):
        env.step(np.array([5.0, -5.0], np.float32))
    clipped_ee = env.backend.ee_position()
    env.reset(seed=0)
    for _ in range(30):
        env.step(np.array([1.0, -1.0], np.float32))
    np.testing.assert_allclose(clipped_ee, env.backend.ee_position(), atol=1e-9)


def _centroid(mask: np.ndarray) -> np.ndarray:
    rows, cols = np.nonzero(mask)
    return np.array([cols.mean() + 0.5, rows.mean() + 0.5])


def test_cost_matches_the_rendered_full_frame(reacher_env):
    """Find the red object and the blue end-effector marker in the 640x480 frame by colour; their
    centroids must sit where the camera model projects them, and give the same cost."""
    env = reacher_env
    observation, info = env.reset(seed=3)
    for action in ([0.6, -0.5], [-0.7, 0.4], [0.2, 0.8]):
        for _ in range(15):
            _, _, _, _, info = env.step(np.array(action, np.float32))
        frame = env.render().astype(int)
        assert frame.shape == (480, 640, 3)
        red = (frame[..., 0] > 150) & (frame[..., 1] < 90) & (frame[..., 2] < 90)
        blue = (frame[..., 2] > 150) & (frame[..., 0] < 90)
        object_seen, ee_seen = _centroid(red), _centroid(blue)
        np.testing.assert_allclose(object_seen, info["object_px"], atol=2.0)
        # 3.5 px for the marker: a sphere seen in perspective, its top partly behind the tip.
        np.testing.assert_allclose(ee_seen, info["ee_px"], atol=3.5)
        seen_cost = np.linalg.norm(object_seen - ee_seen) / np.hypot(640, 480)
        assert seen_cost == pytest.approx(info["cost"], abs=4.0 / 800)


def test_image_axes_match_the_action_axes(env):
    """+x of the action moves the marker right in the image, +y moves it up."""
    env.reset(seed=0)
    for _ in range(20):
        _, _, _, _, info = env.step(np.array([0.0, 0.0], np.float32))
    centre = info["ee_px"]
    for _ in range(20):
        _, _, _, _, info = env.step(np.array([0.5, 0.5], np.float32))
    assert info["ee_px"][0] > centre[0] + 50 and info["ee_px"][1] < centre[1] - 50


def test_observation_is_the_whole_field_downsampled(env):
    """The 64x64 observation equals the 640x480 frame area-averaged, up to render differences."""
    from dcoach.arm import resize_area
    observation, _ = env.reset(seed=2)
    downsampled = resize_area(env.render(), 64, 64).astype(int)
    assert np.mean(np.abs(downsampled - observation.astype(int))) < 6.0


def test_teacher_action_tracks_the_object_and_beats_home(reacher_env):
    env = reacher_env
    costs = {"teacher": [], "home": []}
    for name in costs:
        _, info = env.reset(seed=4)
        for _ in range(200):
            action = info["teacher_action"] if name == "teacher" else env.home_action
            _, _, _, _, info = env.step(action)
            costs[name].append(info["cost"])
    assert np.mean(costs["teacher"]) < 0.02
    assert np.mean(costs["teacher"]) < 0.2 * np.mean(costs["home"])


@pytest.mark.parametrize("task", sorted(TASKS))
def test_state_observation_matches_the_simulator_read_by_name(task):
    from dcoach.arm import EnvConfig
    environment = TASKS[task](EnvConfig(obs="state"))
    check_env(environment, skip_render_check=True)
    space = environment.observation_space
    assert space.shape == (7,) and space.dtype == np.float32
    assert np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))
    data, model, workspace = environment.backend.data, environment.backend.model, environment.workspace
    np.testing.assert_allclose(space.low[:3], [model.joint(f"arm/{n}").range[0] for n in ("base_yaw", "shoulder", "elbow")])
    observation, info = environment.reset(seed=3)
    rng = np.random.default_rng(3)
    for step in range(30):
        joints = [data.joint(f"arm/{n}").qpos[0] for n in ("base_yaw", "shoulder", "elbow")]
        ee = (data.site("arm/ee").xpos[:2] - workspace.center) / workspace.half_extent
        obj = (data.body("object").xpos[:2] - workspace.center) / workspace.half_extent
        np.testing.assert_allclose(observation, np.concatenate([joints, ee, obj]), rtol=1e-5, atol=1e-6)
        assert observation.dtype == np.float32 and space.contains(observation)
        observation, _, terminated, truncated, info = environment.step(rng.uniform(-1, 1, 2).astype(np.float32))
        if terminated or truncated:
            observation, info = environment.reset(seed=step)
    environment.close()
