"""The policy alone over time (--held-out-every): copies of the policy kept at fixed points of
teacher time, scored after the session on the held-out episodes, exactly the same when the
session is stopped and resumed between them."""

import csv
import json

import numpy as np
import pytest

from dcoach import load_policy
from dcoach.session.held_out import HELD_OUT_FILE, HeldOutPoint, run_held_out
from dcoach.registry import task_spec
from tasks.teach import run_teaching_command

SHORT = ["--teacher", "sim", "--torch-threads", "1", "--quiet", "--episode-seconds", "2",
         "--held-out-episodes", "2", "--held-out-every", "0.05"]
"""20-step episodes, two held-out episodes a point, a point every 30 steps (3 s)."""


def rows(folder) -> list[dict]:
    with open(folder / HELD_OUT_FILE) as stream:
        return list(csv.DictReader(stream))


# One worker runs this module (pytest -n 2 --dist loadgroup): the module fixture below is made once.
pytestmark = pytest.mark.xdist_group("test_held_out")


@pytest.fixture(scope="module")
def whole(tmp_path_factory):
    out = tmp_path_factory.mktemp("whole")
    summary = run_teaching_command("reacher", [*SHORT, "--minutes", "0.12", "--out", str(out)])
    return out, summary


def test_the_curve_runs_from_minute_0_to_the_final_policy(whole):
    out, summary = whole
    curve = summary.held_out_curve
    assert [point["minute"] for point in curve] == [0.0, 0.05, 0.1, 0.12]  # the end falls between points
    assert all(point["episodes"] == 2 and point["return"] is None for point in curve)
    # the last point is the final policy's figure the summary has always had
    assert curve[-1]["cost"] == pytest.approx(summary.held_out_cost, rel=1e-12)
    assert json.loads((out / "summary.json").read_text())["held_out_curve"] == curve
    written = rows(out)
    assert [(float(row["minute"]), int(row["episode"])) for row in written] == [
        (minute, episode) for minute in (0.0, 0.05, 0.1, 0.12) for episode in (0, 1)]
    for point in curve:  # the summary's points are the step-weighted means of the file's episodes
        episodes = [row for row in written if float(row["minute"]) == point["minute"]]
        steps = np.array([int(row["steps"]) for row in episodes])
        costs = np.array([float(row["cost"]) for row in episodes])
        assert point["cost"] == pytest.approx(float(np.sum(costs * steps) / np.sum(steps)), rel=1e-12)


def test_the_final_point_is_the_saved_policy_scored_alone(whole):
    out, summary = whole
    spec = task_spec("reacher")
    policy, _ = load_policy(out / "policy.pt", "reacher")
    env = spec.make_env(config=spec.env_config(episode_seconds=2.0), task=spec.task_config())
    try:
        point = HeldOutPoint.of(run_held_out(env, policy.act, 2, seed=0))
    finally:
        env.close()
    assert point.cost == pytest.approx(summary.held_out_curve[-1]["cost"], rel=1e-9)
    # the untrained policy of minute 0 is another policy: its figure differs
    assert summary.held_out_curve[0]["cost"] != pytest.approx(point.cost, rel=1e-6)


def test_a_stop_and_resume_between_points_gives_the_same_curve(whole, tmp_path):
    out, _ = whole
    folder = tmp_path / "session"
    run_teaching_command("reacher", [*SHORT, "--minutes", "0.07", "--session", str(folder)])
    summary = run_teaching_command("reacher", [*SHORT, "--minutes", "0.12", "--resume", str(folder)])
    assert summary.held_out_curve == json.loads((out / "summary.json").read_text())["held_out_curve"]
    assert rows(folder) == rows(out)


def test_held_out_every_needs_held_out_episodes(capsys):
    with pytest.raises(SystemExit) as stopped:
        run_teaching_command("reacher", ["--teacher", "sim", "--held-out-every", "2"])
    assert stopped.value.code == 2
    assert "--held-out-episodes N" in capsys.readouterr().err


def test_ddpg_scores_its_actor_alone_at_each_point_of_its_training(tmp_path):
    """DDPG's held-out curve (the claims study's claim 4): its actor at minutes 0, 0.05 and 0.1,
    the last after learning, so that the curve can tell learning from none."""
    from tasks.ddpg import DDPGConfig, run_ddpg
    summary = run_ddpg("reacher", task_spec("reacher").make_env, 3, 0.1, tmp_path,
                       DDPGConfig(learning_starts=10, updates_per_second=2.0), held_out_episodes=1,
                       held_out_every=0.05)
    with open(tmp_path / HELD_OUT_FILE) as stream:
        rows = list(csv.DictReader(stream))
    assert [float(row["minute"]) for row in rows] == [0.0, 0.05, 0.1]
    assert rows[0]["cost"] != rows[2]["cost"]  # the final actor is not the initial one
    assert [point["minute"] for point in summary.held_out_curve] == [0.0, 0.05, 0.1]
    assert summary.held_out_cost == pytest.approx(float(rows[2]["cost"]))
    assert json.loads((tmp_path / "summary.json").read_text())["held_out_curve"] == summary.held_out_curve
