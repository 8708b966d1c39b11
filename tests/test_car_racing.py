"""Car Racing: the environment's contract, the expert on a few tracks, the learner within
per-dimension bounds, the coupled key map, and a tiny session and evaluation end to end."""

import csv
import json

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from dcoach import AgentConfig, DCoachAgent, load_policy, make_agent, save_policy
from dcoach.car import ACTION_HIGH, ACTION_LOW, CarRacingConfig, make_env
from benchmarks.car_expert import run_track
from dcoach.errors import ConfigError
from dcoach.policy_teacher import PolicyOracle, TeacherSource, checkpoint_digest, load_teacher_policy
from dcoach.session.contract import TeachableEnv
from dcoach.session.controls import LoopStatus
from dcoach.session.keys import KeyMap, status_line
from dcoach.registry import task_spec
from dcoach.session.settings import Setting, UserLayer, layered_settings
from tasks.session_plan import plan_session
from tasks.teaching_command_line import read_command_line
from tests.fake_env import BoundedSquareEnv, teach

TINY = ["--teacher", "sim", "--quiet", "--torch-threads", "1", "--minutes", "0.05", "--episode-steps", "60"]
"""A session of 150 steps whose episodes end after 60, so that two of them are scored."""


@pytest.fixture(scope="module")
def env():
    environment = make_env()
    yield environment
    environment.close()


def test_the_env_passes_gymnasiums_checker_and_the_session_contract(env):
    check_env(env, skip_render_check=True)
    assert isinstance(env.unwrapped, TeachableEnv) and env.control_period == pytest.approx(1 / 50)
    assert env.observation_space.shape == (64, 64, 1) and env.observation_space.dtype == np.uint8
    np.testing.assert_array_equal(env.action_space.low, [-1, 0, 0])
    np.testing.assert_array_equal(env.action_space.high, [1, 1, 1])
    registered = gym.make("dcoach/CarRacing-v0")
    assert registered.spec.max_episode_steps == 1000 and registered.metadata["render_fps"] == 50
    registered.close()


def test_the_image_size_and_colour_are_configurable():
    colour = make_env(CarRacingConfig(image_size=32, colour=True))
    observation, _ = colour.reset(seed=0)
    assert observation.shape == (32, 32, 3) == colour.observation_space.shape
    colour.close()
    with pytest.raises(ConfigError, match="image_size must lie in"):
        CarRacingConfig(image_size=200)


def test_the_same_seed_gives_the_same_track_observations_and_teacher(env):
    other = make_env()
    actions = np.random.default_rng(0).uniform(ACTION_LOW, ACTION_HIGH, size=(40, 3)).astype(np.float32)
    runs = []
    for world in (env, other):
        observation, info = world.reset(seed=7)
        frames, teacher = [observation], [info["teacher_action"]]
        for action in actions:
            observation, _, _, _, info = world.step(action)
            frames.append(observation)
            teacher.append(info["teacher_action"])
        runs.append((np.stack(frames), np.stack(teacher)))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])
    other.reset(seed=8)
    assert len(other.track) != len(env.track) or not np.array_equal(other.track.points, env.track.points)
    other.close()


def test_an_action_repeat_holds_each_action_for_its_frames_and_sums_their_rewards():
    every_frame, every_second = make_env(), make_env(CarRacingConfig(action_repeat=2, episode_steps=41))
    assert every_second.control_period == pytest.approx(2 * every_frame.control_period) == pytest.approx(0.04)
    actions = np.random.default_rng(1).uniform(ACTION_LOW, ACTION_HIGH, size=(20, 3)).astype(np.float32)
    every_frame.reset(seed=5)
    every_second.reset(seed=5)
    for step, action in enumerate(actions):
        rewards = [every_frame.step(action)[1] for _ in range(2)]
        observation, reward, terminated, truncated, info = every_second.step(action)
        np.testing.assert_array_equal(observation, every_frame.observation(every_frame.car_racing.state))
        assert reward == pytest.approx(sum(rewards)) and not terminated and not truncated
        assert every_second.steps == 2 * (step + 1)
    *_, truncated, _ = every_second.step(actions[0])  # frame 41 is the episode's last: one frame held
    assert truncated and every_second.steps == 41
    with pytest.raises(ConfigError, match="action_repeat must be"):
        CarRacingConfig(action_repeat=0)
    every_frame.close(), every_second.close()


def test_actions_are_clipped_to_the_bounds_and_the_teachers_lie_within_them(env):
    _, info = env.reset(seed=1)
    for _ in range(30):
        assert np.all(info["teacher_action"] >= ACTION_LOW) and np.all(info["teacher_action"] <= ACTION_HIGH)
        _, reward, _, _, info = env.step(np.array([3.0, -2.0, 5.0], dtype=np.float32))  # clipped, not refused
        assert np.isfinite(reward) and "cost" not in info


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_expert_drives_along_the_track(env, seed):
    """The first 5 s of three tracks: it visits tiles fast (a full lap is 260-330 tiles in about
    900 frames) and never leaves the road (half as wide as the 6.7 units from the centre line)."""
    _, info = env.reset(seed=seed)
    total, worst = 0.0, 0.0
    for _ in range(250):
        _, reward, terminated, truncated, info = env.step(info["teacher_action"])
        total += reward
        position = np.array(env.car_racing.car.hull.position)
        worst = max(worst, float(np.linalg.norm(env.track.points[env.track.nearest(position)] - position)))
        assert not (terminated or truncated)
    assert info["tiles"] >= 60 and total >= 180 and worst < 6.0, (info["tiles"], total, worst)


def test_a_label_and_an_action_never_leave_per_dimension_bounds():
    world = BoundedSquareEnv()
    agent = make_agent(world.observation_space, world.action_space, AgentConfig(variant="C", error_magnitude=(1.0, 0.7, 0.7)),
                       seed=0)
    rng = np.random.default_rng(0)
    for _ in range(200):
        action = rng.uniform(-3, 3, size=3).astype(np.float32)
        h = rng.integers(-1, 2, size=3)
        label = agent.label(action, h)
        assert np.all(label >= world.LOW) and np.all(label <= world.HIGH)
    np.testing.assert_allclose(agent.label(np.array([0.0, 0.5, 0.2]), np.array([1, 1, -1])), [1.0, 1.0, 0.0])
    with torch_weights_scaled(agent.network, 50.0):  # saturated tanh: the bounds themselves, never past them
        actions = np.stack([agent.act(rng.integers(0, 256, size=(32, 32, 3), dtype=np.uint8)) for _ in range(50)])
    assert np.all(actions >= world.LOW) and np.all(actions <= world.HIGH)
    assert actions[:, 1:].min() >= 0.0 and np.any(actions[:, 1:] > 0.5)


def torch_weights_scaled(network, factor: float):
    """A context in which the head's last layer's weights are `factor` times larger."""
    import contextlib

    import torch

    @contextlib.contextmanager
    def scaled():
        last = [module for module in network.head.layers if isinstance(module, torch.nn.Linear)][-1]
        saved = last.weight.detach().clone()
        with torch.no_grad():
            last.weight.mul_(factor)
        try:
            yield
        finally:
            with torch.no_grad():
                last.weight.copy_(saved)
    return scaled()


def test_the_learner_learns_within_the_bounds_and_a_checkpoint_keeps_them(tmp_path):
    world = BoundedSquareEnv()
    agent = make_agent(world.observation_space, world.action_space, AgentConfig(variant="C", error_magnitude=0.2),
                       seed=0)
    errors = teach(agent, world, steps=400)
    assert np.mean(errors[-100:]) < np.mean(errors[:100])
    save_policy(tmp_path / "policy.pt", agent.policy, "fake")
    network, _ = load_policy(tmp_path / "policy.pt")
    np.testing.assert_array_equal(network.action_low, world.LOW)
    observation, _ = world.reset(seed=3)
    np.testing.assert_array_equal(network.act(observation), agent.act(observation))


def head_outputs(network, values) -> None:
    """Make the network's head output tanh(...) = `values` (A,) whatever the input: the last layer's
    weights zero, its bias atanh(values)."""
    import torch

    last = [module for module in network.head.layers if isinstance(module, torch.nn.Linear)][-1]
    with torch.no_grad():
        last.weight.zero_()
        last.bias.copy_(torch.atanh(torch.tensor(values, dtype=torch.float32)))


def test_the_action_mapping_scales_or_clips_the_heads_tanh_onto_the_bounds():
    import torch

    from dcoach.networks import DCoachNetwork, NetworkConfig
    t = torch.tensor([[-0.5, -0.5, 0.5], [1.0, 1.0, -1.0]])
    scaled = DCoachNetwork((32, 32, 1), 3, NetworkConfig(), ACTION_LOW, ACTION_HIGH)
    clipped = DCoachNetwork((32, 32, 1), 3, NetworkConfig(action_mapping="clipped"), ACTION_LOW, ACTION_HIGH)
    np.testing.assert_allclose(scaled.to_bounds(t), [[-0.5, 0.25, 0.75], [1.0, 1.0, 0.0]])
    np.testing.assert_allclose(clipped.to_bounds(t), [[-0.5, 0.0, 0.5], [1.0, 1.0, 0.0]])
    np.testing.assert_array_equal(clipped.to_fitted(t), t)  # the reference fits the tanh itself
    np.testing.assert_allclose(scaled.to_fitted(t), scaled.to_bounds(t))
    unit = DCoachNetwork((32, 32, 1), 2, NetworkConfig(action_mapping="clipped"))  # [-1, 1]: nothing to map
    assert not unit.clipped and torch.equal(unit.to_bounds(t[:, :2]), t[:, :2])
    with pytest.raises(ConfigError, match="unknown action_mapping 'wrapped'; allowed: scaled, clipped"):
        NetworkConfig(action_mapping="wrapped")


@pytest.mark.parametrize("mapping, action, label", [
    # tanh (0.2, -0.6, 0.4); h = (+1, +1, -1) with e = 1
    ("scaled", [0.2, 0.2, 0.7], [1.0, 1.0, 0.0]),      # gas (t + 1) / 2 = 0.2: + 1 reaches the top
    ("clipped", [0.2, 0.0, 0.4], [1.0, 0.4, 0.0])])    # gas clipped to 0, its label -0.6 + 1 (the reference's)
def test_a_correction_label_under_each_action_mapping(mapping, action, label):
    world = BoundedSquareEnv()
    from dcoach.networks import NetworkConfig
    config = AgentConfig(variant="C", error_magnitude=1.0, network=NetworkConfig(action_mapping=mapping))
    agent = make_agent(world.observation_space, world.action_space, config, seed=0)
    head_outputs(agent.network, [0.2, -0.6, 0.4])
    observation, _ = world.reset(seed=0)
    taken = agent.act(observation)
    np.testing.assert_allclose(taken, action, atol=1e-6)
    made = agent.correction_label(observation, taken, np.array([1, 1, -1]))
    np.testing.assert_allclose(made, label, atol=1e-6)
    stats = agent.learn(observation, taken, np.array([1, 1, -1]))
    np.testing.assert_allclose(stats.label, label, atol=1e-6)
    if mapping == "clipped":  # the update moves the tanh below the bound up, where the action shows nothing
        assert agent.network.fitted(agent_input(observation))[0, 1] > -0.6


def agent_input(observation):
    from dcoach.networks import observations_to_tensor
    return observations_to_tensor(observation[None])


def test_the_paper_preset_maps_the_cars_actions_as_the_reference_and_old_policies_keep_theirs(tmp_path):
    import torch

    from dcoach.session.settings import resolve_settings
    from tasks.teaching_command_line import read_command_line

    def mapping(preset: str) -> str:
        spec = task_spec("car_racing")
        request = read_command_line(spec, ["--teacher", "sim", "--preset", preset])
        return resolve_settings(spec, request.user).agent.network.action_mapping
    assert mapping("paper") == "clipped" and mapping("tuned") == "scaled"
    world = BoundedSquareEnv()
    agent = make_agent(world.observation_space, world.action_space, AgentConfig(variant="C"), seed=0)
    head_outputs(agent.network, [0.2, -0.6, 0.4])
    save_policy(tmp_path / "policy.pt", agent.policy, "fake")
    payload = torch.load(tmp_path / "policy.pt", weights_only=False)
    del payload["network_config"]["action_mapping"]  # a policy saved before the setting existed
    torch.save(payload, tmp_path / "old.pt")
    old, _ = load_policy(tmp_path / "old.pt")
    observation, _ = world.reset(seed=0)
    assert old.config.action_mapping == "scaled"
    np.testing.assert_allclose(old.act(observation), [0.2, 0.2, 0.7], atol=1e-6)
    shipped, _ = load_policy(task_spec("car_racing").shipped_teacher)
    assert shipped.config.action_mapping == "scaled" and not shipped.clipped


def test_e_per_dimension_is_a_comma_list_of_the_actions_size():
    request = read_command_line(task_spec("car_racing"), ["--teacher", "sim", "--error-magnitude", "1,0.5,0.5"])
    assert request.user.values["AgentConfig.error_magnitude"] == (1.0, 0.5, 0.5)
    # the task's own: e = 1 on every dimension
    assert layered_settings(task_spec("car_racing"), UserLayer())["AgentConfig.error_magnitude"] == Setting(1.0, "task",
                                                                                                          "tuned")
    with pytest.raises(ConfigError, match="e for 2 action dimensions; this task has 3"):
        DCoachAgent((32, 32, 3), 3, AgentConfig(error_magnitude=(1.0, 1.0)))
    assert AgentConfig.from_dict(AgentConfig(error_magnitude=(1.0, 0.5)).to_dict() | {"error_magnitude": [1.0, 0.5]}
                                 ).error_magnitude == (1.0, 0.5)


def test_the_keyboard_map_drives_the_coupled_actions():
    key_map = KeyMap.from_file("car_racing")
    assert key_map.correction({"up"}).tolist() == [0, 1, -1]      # more gas, less brake
    assert key_map.correction({"down"}).tolist() == [0, -1, 1]    # less gas, more brake
    assert key_map.correction({"left"}).tolist() == [-1, -1, 0]   # steer left, less gas
    assert key_map.correction({"right", "up"}).tolist() == [1, 0, -1]
    plan = plan_session(task_spec("car_racing"), ["--teacher", "keyboard"])
    assert plan.key_map == key_map
    status = LoopStatus(time=6.0, total=60.0, paused=False, learning=True, corrections=3, episode=0, cost=None,
                        overruns=0, h=None, episode_return=12.5)
    assert "return 12.5" in status_line(status) and "cost" not in status_line(status)


def test_the_command_has_no_real_arm_options(capsys):
    with pytest.raises(SystemExit):
        read_command_line(task_spec("car_racing"), ["--help"])
    text = capsys.readouterr().out
    assert "--episode-steps" in text and "--lookahead" in text and "docs/car-racing.md" in text
    assert "--port" not in text and "--calibration" not in text
    assert text.startswith("usage: python -m tasks.car_racing --teacher sim|keyboard|policy[:PATH] [options]")
    with pytest.raises(SystemExit):
        plan_session(task_spec("car_racing"), ["--teacher", "sim", "--backend", "real"])


def test_the_shipped_teacher_policy_drives_a_lap_from_the_image(env):
    """`--teacher policy` without a PATH is the image policy the package ships (under a few MB):
    alone, from the 64x64 grey view, it drives a whole seeded track to the shipped teacher's target
    return (it scored 914 on this one, 902 over 20; benchmarks.car_expert --policy)."""
    spec = task_spec("car_racing")
    source = TeacherSource.parse("policy", spec.teachers, spec.shipped_teacher)
    assert source.path == spec.shipped_teacher and source.path.stat().st_size < 3_000_000
    driven = PolicyOracle(env, load_teacher_policy(source.path, "car_racing"))
    total, tiles, track_tiles, frames = run_track(driven, seed=5)
    assert total >= 700 and tiles >= 0.95 * track_tiles, (total, tiles, track_tiles, frames)


def test_a_session_taught_by_the_shipped_policy_keeps_it_and_resumes_with_it(tmp_path):
    from tasks.teach import run_teaching_command
    kept = tmp_path / "kept"
    run_teaching_command("car_racing", ["--teacher", "policy", "--quiet", "--torch-threads", "1", "--minutes", "0.02",
                                        "--episode-steps", "30", "--session", str(kept)])
    shipped = task_spec("car_racing").shipped_teacher
    manifest = json.loads((kept / "session.json").read_text())
    assert manifest["teacher_policy"] == {"path": str(shipped), "sha256": checkpoint_digest(shipped)}
    resumed = run_teaching_command("car_racing", ["--teacher", "policy", "--quiet", "--minutes", "0.03",
                                                  "--resume", str(kept)])
    assert resumed.steps == 90


def test_a_tiny_session_writes_the_return_metric(tmp_path):
    from tasks.teach import run_teaching_command
    out = tmp_path / "run"
    run_teaching_command("car_racing", [*TINY, "--out", str(out), "--session", str(tmp_path / "kept")])
    written = json.loads((out / "summary.json").read_text())
    assert written["metric"] == "return" and "final_cost" not in written and "teacher_cost" not in written
    assert written["return_episodes"] == 2 and written["steps"] == 150
    assert written["teacher_return"] > written["home_return"] and np.isfinite(written["final_return"])
    with open(out / "rewards.csv") as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) == 150 and sum(int(row["episode_end"]) for row in rows) == 2
    first = sum(float(row["reward"]) for row in rows if row["episode"] == "0")
    assert written["final_return"] == pytest.approx((first + sum(float(row["reward"]) for row in rows
                                                                 if row["episode"] == "1")) / 2)
    assert (out / "policy.pt").is_file() and not (out / "costs.csv").exists()
    resumed = run_teaching_command("car_racing", ["--teacher", "sim", "--quiet", "--minutes", "0.06",
                                                  "--resume", str(tmp_path / "kept")])
    assert resumed.steps == 180 and resumed.metric == "return"
    from tasks.replay import replay_session
    replayed = replay_session(tmp_path / "kept", "C", None, tmp_path / "replay", 2)
    assert np.isfinite(replayed["mean_return"]) and "mean_cost" not in replayed


def test_the_paper_preset_counts_teacher_time_at_the_papers_loop_rate(tmp_path):
    from tasks.teach import run_teaching_command
    for preset, rate, steps in (("paper", 20.5, 62), ("tuned", 50.0, 150)):
        out = tmp_path / preset
        run_teaching_command("car_racing", [*TINY, "--preset", preset, "--out", str(out), "--held-out-episodes", "1",
                                            "--held-out-every", "0.025", "--episode-steps", "20"])
        written = json.loads((out / "summary.json").read_text())
        assert written["hz"] == rate and written["steps"] == steps  # 3 s of teacher time
        assert [point["minute"] for point in written["held_out_curve"]] == pytest.approx([0, 0.025, 0.05], abs=1e-3)


def test_a_tiny_evaluation_reports_return_against_teacher_time(tmp_path, capsys):
    from tasks.evaluate import main
    main(["--task", "car_racing", "--variants", "A", "--sessions", "1", "--minutes", "0.05", "--workers", "1",
          "--out", str(tmp_path), "--", "--episode-steps", "60"])
    table = capsys.readouterr().out
    assert "final return" in table and "home action" in table
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["metric"] == "return" and "final_return" in summary["variants"]["A"]
    assert summary["teacher_return"]["median"] > summary["home_return"]["median"]
    assert set(summary["variants"]["A"]["teacher_minutes_to"]) == {"0.5x_teacher", "0.8x_teacher", "0.95x_teacher"}
    with open(tmp_path / "curves.csv") as stream:
        rows = list(csv.DictReader(stream))
    assert rows and set(rows[0]) == {"variant", "session", "time_s", "return"}
    assert (tmp_path / "curves.png").stat().st_size > 0


def test_a_sweep_taught_by_the_shipped_policy_teaches_its_sessions_and_baseline_with_it(tmp_path, capsys):
    """`tasks.sweep --teacher policy` (the paper's set-up): every taught session records the
    checkpoint, the teacher baseline is that policy acting (not the expert), and the folder
    refuses to continue with another teacher."""
    from tasks.jobs import run_reference_job
    from tasks.sweep import main
    shipped = task_spec("car_racing").shipped_teacher
    out = tmp_path / "sweep"
    main(["--task", "car_racing", "--variants", "A", "teacher", "--sessions", "1", "--minutes", "0.05",
          "--workers", "1", "--teacher", "policy", "--out", str(out), "--", "--episode-steps", "60"])
    assert json.loads((out / "sweep.json").read_text())["teacher"] == f"policy:{shipped}"
    taught = json.loads((out / "sessions" / "defaults" / "A-0" / "summary.json").read_text())
    assert taught["settings"]["teacher_policy"] == {"path": str(shipped), "sha256": checkpoint_digest(shipped)}
    assert f"--teacher policy:{shipped}" in (out / "sweep.csv").read_text()  # each row's command reruns it alone
    from tasks.ablation import folder_report
    assert folder_report(out)[0].startswith("### car_racing --episode-steps 60 (seeds 0-0, 0.05 min, taught by "
                                            "the shipped image teacher)")

    def rewards(folder):
        with open(folder / "rewards.csv") as stream:
            return [float(row["reward"]) for row in csv.DictReader(stream)]
    expert = tmp_path / "expert"
    run_reference_job("car_racing", "teacher", 0, 0.05, expert)
    driven = rewards(out / "sessions" / "defaults" / "teacher-0")
    assert len(driven) == 150 and driven != rewards(expert)
    with pytest.raises(SystemExit):
        main(["--task", "car_racing", "--variants", "A", "teacher", "--sessions", "1", "--minutes", "0.05",
              "--workers", "1", "--out", str(out), "--", "--episode-steps", "60"])
    assert f"teacher: the folder has 'policy:{shipped}', this command 'sim'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["--task", "car_racing", "--teacher", "keyboard", "--out", str(tmp_path / "k")])
    assert "a batch of sessions is taught by a program; allowed: sim, policy[:PATH]" in capsys.readouterr().err
