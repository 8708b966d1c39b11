"""Duckie Racing: the inverse kinematics, gamma's d and theta on hand-placed poses, the metric and
the end off the road, the camera, determinism, gymnasium's checker, the key map and a short session."""

import json
import math

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from dcoach.duckie import DuckieConfig, LaneCurve, body_speeds, lane_reward, make_env, wheel_speeds
from dcoach.duckie.kinematics import MAX_ANGULAR_SPEED, MAX_LINEAR_SPEED, MAX_WHEEL_SPEED, WHEEL_BASE, WHEEL_RADIUS
from dcoach.duckie.track import LANE_OFFSET, TILE_SIZE, tile_path
from dcoach.errors import ConfigError
from dcoach.session.contract import TeachableEnv
from dcoach.session.keys import KeyMap
from dcoach.registry import task_spec


@pytest.fixture(scope="module")
def env():
    environment = make_env()
    yield environment
    environment.close()


def test_the_inverse_kinematics_gives_wheel_speeds_in_rad_per_s():
    np.testing.assert_allclose(wheel_speeds([1.0, 0.0]), [MAX_LINEAR_SPEED / WHEEL_RADIUS] * 2)
    spin = MAX_ANGULAR_SPEED * WHEEL_BASE / 2 / WHEEL_RADIUS
    np.testing.assert_allclose(wheel_speeds([0.0, 1.0]), [-spin, spin])  # left turn: the right wheel ahead
    np.testing.assert_allclose(wheel_speeds([0.0, 0.0]), [0.0, 0.0])
    np.testing.assert_allclose(wheel_speeds([5.0, -3.0]), wheel_speeds([1.0, -1.0]))  # clipped to [-1, 1]
    for action in np.random.default_rng(0).uniform(-1, 1, size=(50, 2)):
        speeds = wheel_speeds(action)
        assert np.all(np.abs(speeds) <= MAX_WHEEL_SPEED)
        v, w = body_speeds(speeds)
        assert v == pytest.approx(action[0] * MAX_LINEAR_SPEED) and w == pytest.approx(action[1] * MAX_ANGULAR_SPEED)


def test_the_map_closes_and_has_both_kinds_of_curve():
    path = tile_path("SSSLSLLRRLSLSL")
    assert {kind for _, _, kind in path} == {"S", "L", "R"} and len(path) == 14
    with pytest.raises(ConfigError, match="does not close"):
        tile_path("SSL")


@pytest.mark.parametrize("s", [0.3, 2.1, 3.4, 4.0, 4.4, 4.6, 7.0])  # straights, left curves, the S-bend's right curves
def test_d_and_theta_on_hand_placed_poses(s):
    curve = LaneCurve()
    point, heading = curve.frame(s)
    left = np.array([-math.sin(heading), math.cos(heading)])
    on = curve.lane_pose(*point, heading)
    assert on.d == pytest.approx(0, abs=1e-12) and on.theta == pytest.approx(1) and on.s == pytest.approx(s)
    beside = curve.lane_pose(*(point + 0.05 * left), heading)
    assert beside.d == pytest.approx(0.05) and beside.theta == pytest.approx(1) and beside.road_distance == 0
    assert curve.lane_pose(*(point - 0.05 * left), heading).d == pytest.approx(-0.05)  # right is negative
    assert curve.lane_pose(*point, heading + math.pi / 2).theta == pytest.approx(0, abs=1e-12)
    assert curve.lane_pose(*point, heading + math.pi).theta == pytest.approx(-1)
    if curve.segment_at(s)[0].kind == "R":
        return  # a right curve's right edge is its corner: past it lies the next tile's road
    # Past the white line on the right: off the road by what lies beyond its edge.
    off = curve.lane_pose(*(point - (TILE_SIZE / 2 - LANE_OFFSET + 0.04) * left), heading)
    assert off.road_distance == pytest.approx(0.04, abs=1e-9)


def test_the_segment_of_the_point_on_a_right_curve_is_an_exact_circle():
    curve = LaneCurve()
    right = next(segment for segment in curve.segments if segment.kind == "R")
    assert right.radius == pytest.approx(TILE_SIZE / 2 - LANE_OFFSET)  # 0.3 of a tile: gym-duckietown's
    middle = right.s0 + right.length / 2
    assert curve.curvature(middle) == pytest.approx(-1 / right.radius)
    point, _ = curve.frame(middle)
    assert np.linalg.norm(point - right.centre) == pytest.approx(right.radius)


def test_the_return_rewards_speed_along_the_lane_and_punishes_distance(env):
    curve = env.curve
    assert lane_reward(0.4, curve.lane_pose(*curve.frame(0.3)[0], curve.frame(0.3)[1])) == pytest.approx(40.0)
    _, info = env.reset(seed=0)
    rewards = [env.step(np.array([1.0, 0.0], dtype=np.float32))[1] for _ in range(10)]
    assert rewards[-1] > 20  # driving ahead near the lane
    env.reset(seed=0)
    x, y, yaw = env.robot_pose()
    env.place(x, y, yaw + math.pi)
    rewards = [env.step(np.array([1.0, 0.0], dtype=np.float32))[1] for _ in range(10)]
    assert rewards[-1] < -20  # the wrong way
    env.reset(seed=0)
    assert env.step(env.home_action)[1] <= 0  # standing still: only the distance counts


def test_in_lane_is_the_right_lane_heading_along_it(env):
    """The expert stays in its lane; a robot on the left lane's centre line or facing the wrong way
    is not in it, though the paper's return scores the left lane almost as the right one."""
    from dcoach.duckie.env import RIGHT_LANE
    assert RIGHT_LANE[0] == pytest.approx(-(TILE_SIZE / 2 - 0.048 - LANE_OFFSET)) and RIGHT_LANE[1] == pytest.approx(0.105)
    _, info = env.reset(seed=0)
    assert info["in_lane"]
    x, y, yaw = env.robot_pose()
    point, heading = env.curve.frame(info["s"])
    left = np.array([-math.sin(heading), math.cos(heading)])
    for offset, way, inside in ((0.1, 0.0, True), (0.11, 0.0, False), (2 * LANE_OFFSET, 0.0, False),
                                (-0.12, 0.0, True), (-0.13, 0.0, False), (0.0, math.pi, False)):
        env.place(*(point + offset * left), heading + way)
        assert env.step(env.home_action)[4]["in_lane"] is inside, (offset, way)


def test_the_episode_ends_off_the_road(env):
    _, info = env.reset(seed=1)
    x, y, yaw = env.robot_pose()
    _, heading = env.curve.frame(info["s"])
    env.place(x, y, heading - math.pi / 2)  # facing the right-hand grass
    for step in range(200):
        _, reward, terminated, truncated, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
        if terminated:
            break
    assert terminated and not truncated and step < 30
    assert env.pose.road_distance > 0 and info["d"] < -(TILE_SIZE / 2 - LANE_OFFSET)


def test_the_camera_image_is_64x64_grey_and_follows_the_pose(env):
    first, _ = env.reset(seed=2)
    assert first.shape == (64, 64, 1) and first.dtype == np.uint8 and first.std() > 20  # contrast
    x, y, yaw = env.robot_pose()
    env.place(x, y, yaw + 0.5)
    turned = env.observation()
    assert np.mean(np.abs(turned.astype(int) - first.astype(int))) > 5
    env.place(x, y, yaw)
    np.testing.assert_array_equal(env.observation(), first)
    colour = make_env(DuckieConfig(image_size=32, colour=True))
    assert colour.reset(seed=0)[0].shape == (32, 32, 3)
    colour.close()


def test_a_seeded_reset_is_deterministic_and_starts_at_a_or_b(env):
    other = make_env()
    actions = np.random.default_rng(0).uniform(-1, 1, size=(20, 2)).astype(np.float32)
    runs = []
    for world in (env, other):
        observation, info = world.reset(seed=11)
        frames, rewards = [observation], []
        for action in actions:
            observation, reward, _, _, info = world.step(action)
            frames.append(observation)
            rewards.append(reward)
        runs.append((np.stack(frames), rewards, info["teacher_action"]))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    assert runs[0][1] == runs[1][1]
    np.testing.assert_array_equal(runs[0][2], runs[1][2])
    starts = {other.reset(seed=seed)[1]["start"] for seed in range(8)}
    assert starts == {"A", "B"}
    other.close()


def test_the_env_passes_gymnasiums_checker_and_the_session_contract(env):
    check_env(env, skip_render_check=True)
    assert isinstance(env.unwrapped, TeachableEnv) and env.control_period == pytest.approx(1 / 30)
    np.testing.assert_array_equal(env.home_action, [0, 0])
    assert env.observation_space.shape == (64, 64, 1)


def test_the_expert_drives_laps_in_its_lane():
    """500 frames (17 s, more than a lap) from A and from B: on the road throughout, within a few
    centimetres of gamma, near its top speed."""
    world = make_env()
    world.camera = False  # the expert drives on the state: no image needed
    for seed in (0, 1):
        _, info = world.reset(seed=seed)
        total, worst = 0.0, 0.0
        for _ in range(500):
            _, reward, terminated, _, info = world.step(info["teacher_action"])
            total += reward
            worst = max(worst, abs(info["d"]))
            assert not terminated
        assert worst < 0.06 and total > 500 * 38, (worst, total)
    world.close()


def test_the_key_map_and_the_registry_entry():
    key_map = KeyMap.from_file("duckie")
    assert key_map.correction({"up"}).tolist() == [1, 0] and key_map.correction({"down"}).tolist() == [-1, 0]
    assert key_map.correction({"left"}).tolist() == [-1, 1] and key_map.correction({"right"}).tolist() == [-1, -1]
    spec = task_spec("duckie")
    assert spec.metric == "return" and spec.backends == ("sim",) and spec.key_map == "duckie"
    assert spec.max_episode_steps == 1000
    table = spec.preset_table("tuned")
    assert {dest: table[dest].value for dest in ("AgentConfig.buffer_capacity", "AgentConfig.buffer_min_size",
                                                 "AgentConfig.replay_interval", "AgentConfig.batch_size",
                                                 "TeacherConfig.alpha", "TeacherConfig.tau")} == {
        "AgentConfig.buffer_capacity": 1000, "AgentConfig.buffer_min_size": 20, "AgentConfig.replay_interval": 10,
        "AgentConfig.batch_size": 8, "TeacherConfig.alpha": 0.6, "TeacherConfig.tau": 1.5e-5}


def test_a_short_session_of_a_writes_the_return(tmp_path):
    from tasks.teach import run_teaching_command
    out = tmp_path / "run"
    run_teaching_command("duckie", ["--teacher", "sim", "--quiet", "--torch-threads", "1", "--minutes", "0.05",
                                    "--episode-steps", "40", "--out", str(out)])
    written = json.loads((out / "summary.json").read_text())
    assert written["metric"] == "return" and written["steps"] == 90 and written["return_episodes"] == 2
    assert written["teacher_return"] > written["home_return"]


def test_the_road_texture_paints_the_lines_where_gamma_says():
    from dcoach.duckie.road_texture import GRASS, PIXELS_PER_METRE, ROAD, WHITE, YELLOW, paint_road, texture_extent
    curve = LaneCurve()
    image = paint_road(curve)
    low, high = texture_extent(curve)

    def colour(point):
        column = int((point[0] - low[0]) * PIXELS_PER_METRE)
        row = int((high[1] - point[1]) * PIXELS_PER_METRE)
        return tuple(int(v) for v in image[row, column])
    for s in (0.3, 2.1, 4.4):
        point, heading = curve.frame(s)
        left = np.array([-math.sin(heading), math.cos(heading)])
        assert colour(point) == ROAD  # gamma runs on the dark road, between the lines
        assert colour(point - (TILE_SIZE / 2 - LANE_OFFSET - 0.02) * left) == WHITE  # the right edge's line
        if curve.segment_at(s)[0].kind != "R":  # past a right curve's corner lies the next tile
            assert colour(point - (TILE_SIZE / 2 - LANE_OFFSET + 0.05) * left) == GRASS
    centre_line = set()
    for s in np.linspace(0, TILE_SIZE, 50):  # along the first tile's road centre
        point, heading = curve.frame(s)
        centre_line.add(colour(point + LANE_OFFSET * np.array([-math.sin(heading), math.cos(heading)])))
    assert centre_line == {ROAD, YELLOW}  # dashed


def test_the_shipped_teacher_policy_drives_the_loop_from_the_image():
    """`--teacher policy` without a PATH is the image policy the package ships: alone, from the
    64x64 grey view, it drives 500 frames from A and from B on the road and in its lane, near the
    expert's return (benchmarks.duckie_expert --policy has its 20-episode figures)."""
    from dcoach.policy_teacher import PolicyOracle, TeacherSource, load_teacher_policy
    spec = task_spec("duckie")
    source = TeacherSource.parse("policy", spec.teachers, spec.shipped_teacher)
    assert source.path == spec.shipped_teacher and source.path.stat().st_size < 3_000_000
    driven = PolicyOracle(make_env(), load_teacher_policy(source.path, "duckie"))
    for seed in (0, 1):
        _, info = driven.reset(seed=seed)
        total, in_lane = 0.0, 0
        for _ in range(500):
            _, reward, terminated, _, info = driven.step(info["teacher_action"])  # the policy's action
            total, in_lane = total + reward, in_lane + info["in_lane"]
            assert not terminated
        assert total > 500 * 34 and in_lane >= 0.95 * 500, (total, in_lane)
    driven.close()
