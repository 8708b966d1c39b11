"""Basic D-COACH: a demonstration, the autoencoder pre-trained on it, then the head alone; on the
fake image env (no MuJoCo), and once through the reacher's command."""

import contextlib
import io
import json

import numpy as np
import pytest
import torch

from dcoach import AgentConfig, ConfigError, DCoachAgent, SimulatedTeacher, TeacherConfig, load_policy
from dcoach.session import TeachingSession
from fake_env import SquareEnv

from tasks.teach import run_teaching_command

DEMONSTRATION_STEPS = 200
CONFIG = AgentConfig(variant="basic", demonstration_minutes=DEMONSTRATION_STEPS / 600, pretrain_batch_size=16,
                     pretrain_window=50, pretrain_max_updates=400)


def make_session(config: AgentConfig = CONFIG) -> TeachingSession:
    env = SquareEnv()
    agent = DCoachAgent(env.observation_space.shape, 2, config, seed=0)
    teacher = SimulatedTeacher(TeacherConfig(alpha=1.0, tau=0.0), np.random.default_rng(0))
    return TeachingSession(env, agent, teacher, seed=0)


def parameters(module: torch.nn.Module) -> list[torch.Tensor]:
    return [p.detach().clone() for p in module.parameters()]


def test_basic_demonstrates_pretrains_then_learns_the_head_alone():
    session = make_session()
    reported = []
    session.on_pretrained = reported.append
    initial_head = parameters(session.agent.network.head)
    for step in range(DEMONSTRATION_STEPS):
        oracle = session.info["teacher_action"].copy()
        event = session.step()
        assert event.demonstration and event.label is None
        np.testing.assert_array_equal(event.action, oracle)  # the teacher drove
    agent = session.agent
    assert session.record.demonstration == [True] * DEMONSTRATION_STEPS
    assert agent.step == 0 and len(agent.buffer) == 0 and session.corrections == 0
    assert all(torch.equal(a, b) for a, b in zip(initial_head, parameters(agent.network.head)))
    # Pre-trained right after the last demonstration step, on its images; reported once.
    assert reported == [agent.pretrained] and agent.pretrained.images == DEMONSTRATION_STEPS
    assert 0 < agent.pretrained.updates <= CONFIG.pretrain_max_updates and agent.encoder_frozen
    assert agent.ae_error == pytest.approx(np.mean(list(agent.ae_errors)))
    assert session.demonstration == []

    encoder, decoder = parameters(agent.network.encoder), parameters(agent.network.decoder)
    costs = []
    for _ in range(1000):
        event = session.step()
        assert not event.demonstration
        costs.append(event.info["cost"])
    assert agent.encoder_frozen and session.corrections > 500
    assert all(torch.equal(a, b) for a, b in zip(encoder, parameters(agent.network.encoder)))
    assert all(torch.equal(a, b) for a, b in zip(decoder, parameters(agent.network.decoder)))
    assert any(not torch.equal(a, b) for a, b in zip(initial_head, parameters(agent.network.head)))
    assert np.mean(costs[-200:]) < 0.7 * np.mean(costs[:100]), (np.mean(costs[:100]), np.mean(costs[-200:]))


def test_a_session_stopped_mid_demonstration_continues_exactly():
    whole = make_session()
    for _ in range(DEMONSTRATION_STEPS + 60):
        whole.step()
    first = make_session()
    for _ in range(DEMONSTRATION_STEPS // 2):
        first.step()
    state = first.state_dict()
    assert state["demonstration"].shape == (DEMONSTRATION_STEPS // 2, 32, 32, 3)
    resumed = make_session()
    resumed.load_state_dict(state)
    for _ in range(DEMONSTRATION_STEPS // 2 + 60):
        resumed.step()
    assert resumed.record.cost == whole.record.cost and resumed.record.demonstration == whole.record.demonstration
    assert resumed.agent.pretrained == whole.agent.pretrained
    assert all(torch.equal(a, b) for a, b in zip(resumed.agent.network.state_dict().values(),
                                                 whole.agent.network.state_dict().values()))


def test_basic_needs_a_demonstration_shorter_than_the_session(capsys):
    with pytest.raises(ConfigError, match="demonstration_minutes > 0"):
        AgentConfig(variant="basic", demonstration_minutes=0)
    with pytest.raises(SystemExit) as exit_info:
        run_teaching_command("reacher", ["--teacher", "sim", "--variant", "basic", "--minutes", "1", "--demonstration-minutes", "1"])
    assert exit_info.value.code == 2
    assert "must be shorter than it" in capsys.readouterr().err


def test_the_reacher_command_runs_basic_and_counts_the_demonstration_as_teacher_time(tmp_path):
    out = tmp_path / "basic"
    with contextlib.redirect_stdout(io.StringIO()) as printed:
        summary = run_teaching_command("reacher", ["--teacher", "sim", "--torch-threads", "1", "--variant", "basic", "--minutes", "0.2",
             "--demonstration-minutes", "0.1", "--pretrain-max-updates", "60", "--progress-seconds", "6",
             "--out", str(out)])
    assert "autoencoder pre-trained on the 0.1-min demonstration (60 images)" in printed.getvalue()
    assert summary.steps == 120 and summary.demonstration_minutes == pytest.approx(0.1)
    assert summary.pretraining["images"] == 60 and summary.encoder_frozen
    rows = (out / "costs.csv").read_text().splitlines()
    assert rows[0] == "time_s,cost,corrected,demonstration,frozen"
    flags = [row.split(",")[2:] for row in rows[1:]]
    # The demonstration's steps, then corrections with the encoder frozen for good by the pre-training.
    assert flags[:60] == [["0", "1", "0"]] * 60 and all(flag[1:] == ["0", "1"] for flag in flags[60:])
    assert json.loads((out / "summary.json").read_text())["variant"] == "basic"
    load_policy(out / "policy.pt", task="reacher")
