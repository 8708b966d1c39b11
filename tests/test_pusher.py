"""The pusher task on the real MuJoCo model: a free puck with contact and friction."""

import numpy as np
import pytest

from dcoach.arm.suite.pushing import PusherConfig, make_env


@pytest.fixture(scope="module")
def env():
    environment = make_env()
    yield environment
    environment.close()


def run_expert(env, seed: int) -> tuple[dict, int, list[float]]:
    observation, info = env.reset(seed=seed)
    progress = [info["progress"]]
    for step in range(1, 301):
        observation, _, terminated, truncated, info = env.step(info["teacher_action"])
        progress.append(info["progress"])
        if terminated or truncated:
            return info, step, progress
    raise AssertionError("episode did not end")


def test_the_scripted_expert_pushes_the_puck_out_across_the_bottom(env):
    outcomes = [run_expert(env, seed) for seed in range(20)]
    successes = sum(info["success"] for info, _, _ in outcomes)
    assert successes >= 19, [(i["progress"], steps) for i, steps, _ in outcomes]
    for info, steps, progress in outcomes:
        if info["success"]:
            assert progress[-1] == 1.0 and steps < 300  # success ends the episode early
            assert 0.0 <= min(progress) and max(progress) <= 1.0


def test_the_puck_starts_in_the_upper_part_away_from_the_arm(env):
    for seed in range(10):
        _, info = env.reset(seed=seed)
        puck = env.backend.body_position("object")
        assert 0.0 <= puck[1] <= 0.4 * 0.09 + 1e-9 and abs(puck[0]) <= 0.6 * 0.12 + 1e-9
        assert np.linalg.norm(puck[:2] - env.backend.ee_position()[:2]) > 0.04
        assert info["success"] is False and info["progress"] < 0.5


def test_holding_still_never_succeeds_and_the_puck_rests(env):
    _, info = env.reset(seed=3)
    start = env.backend.body_position("object")
    for _ in range(50):
        _, _, terminated, _, info = env.step(env.home_action)
    assert not terminated and not info["success"]
    np.testing.assert_allclose(env.backend.body_position("object"), start, atol=1e-3)


def test_bad_start_region_is_refused():
    with pytest.raises(ValueError, match="start_low_y"):
        PusherConfig(start_low_y=0.5, start_high_y=0.2)
