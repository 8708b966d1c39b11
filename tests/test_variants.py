"""The variant registry: a method that changes the update only is its module and its entry.

The variant below, registered for these tests alone, is A with another label rule (half the
correction) and a state of its own (the labels it made), rebuilt by a replay feed of its own: it
is taught, resumed and replayed through the normal commands, which know nothing of it.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pytest

from dcoach.agent import AgentConfig, DCoachAgent
from dcoach.errors import ConfigError, SessionError
from dcoach.session import SessionStore
from dcoach.variants import (Replay, VariantSpec, feed_labels, is_variant, register_variant, registered,
                             variant_names, variant_spec)
from tasks.replay import refuse_replay, replay_session
from tasks.teach import run_teaching_command


class HalfStepAgent(DCoachAgent):
    """Variant A whose label moves half as far: y = clip(a + e h / 2); it counts the labels it made."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.labels_made = 0

    def label(self, action: np.ndarray, h: np.ndarray) -> np.ndarray:
        self.labels_made += 1
        return super().label(action, np.asarray(h, dtype=np.float32) / 2)

    def state_dict(self) -> dict:
        return {**super().state_dict(), "labels_made": self.labels_made}

    def load_state_dict(self, state: dict) -> None:
        super().load_state_dict(state)
        self.labels_made = state["labels_made"]


def feed_counted(agent: HalfStepAgent, corrections: Mapping[str, np.ndarray], agent_steps: int,
                 credited: bool = False) -> int:
    """The log's labels, counted as the agent's own (it made each of them in the session)."""
    fed = feed_labels(agent, corrections, agent_steps, credited)
    agent.labels_made += fed
    return fed


HALF_STEP = VariantSpec("A-half", "variant A with half steps", "D-COACH", HalfStepAgent.from_spaces,
                        uses_autoencoder=True, freezes=True, credit_assignment=True,
                        replay=Replay("labels", feed_counted), summary="A, each correction moving the label e/2")

FAST = ["--teacher", "sim", "--quiet", "--torch-threads", "1", "--episode-seconds", "3"]


def test_a_registered_variant_is_taught_resumed_and_replayed_through_the_commands(tmp_path):
    folder = tmp_path / "session"
    with registered(HALF_STEP):
        first = run_teaching_command("reacher", [*FAST, "--variant", "A-half", "--minutes", "0.05",
                                                 "--session", str(folder)])
        assert first.variant == "A-half" and first.corrections > 0
        resumed = run_teaching_command("reacher", [*FAST, "--resume", str(folder), "--minutes", "0.08"])
        store, state = SessionStore.open(folder)
        corrections = store.corrections()
        e = store.manifest["settings"]["agent"]["error_magnitude"]
        # the variant's own label rule made the session's labels
        expected = np.clip(corrections["action"] + e * corrections["h"] / 2, -1, 1)
        np.testing.assert_allclose(corrections["label"], expected, atol=1e-6)
        # its own state went through the save and the resume
        assert state["agent"]["labels_made"] == len(corrections["label"]) == resumed.corrections
        replayed = replay_session(folder, out=tmp_path / "replay", episodes=1)
    assert replayed["variant"] == "A-half" and replayed["corrections"] == resumed.corrections
    assert replayed["mean_cost"] == replayed["session_mean_cost"]  # rebuilt exactly, through its own feed
    assert not is_variant("A-half")  # registered for the test alone
    with pytest.raises(SystemExit):
        run_teaching_command("reacher", [*FAST, "--variant", "A-half", "--minutes", "0.01"])


def test_the_registry_names_its_variants_and_refuses_a_name_twice():
    assert variant_names() == ("A", "B", "C", "basic", "coach", "hg-dagger", "bd-coach", "clic")
    with pytest.raises(ConfigError, match="unknown variant 'Z'; allowed: A, B, C, basic, coach, hg-dagger, bd-coach, "
                                          "clic"):
        AgentConfig(variant="Z")
    with pytest.raises(ConfigError, match="registered already"):
        register_variant(variant_spec("A"))
    with registered(HALF_STEP):
        config = AgentConfig(variant="A-half", ae_threshold=0.01)
        assert config.freezes_encoder and config.uses_autoencoder and not config.intervenes
        with pytest.raises(ConfigError, match="on --obs state use one of C, coach, hg-dagger, bd-coach, clic"):
            DCoachAgent((4,), 2, config)


def test_what_the_shipped_variants_declare():
    spec = {name: variant_spec(name) for name in variant_names()}
    assert [n for n, s in spec.items() if s.uses_autoencoder] == ["A", "B"]
    assert [n for n, s in spec.items() if s.freezes] == ["A"]
    assert [n for n, s in spec.items() if s.demonstrates] == ["basic"]
    assert [n for n, s in spec.items() if s.intervenes] == ["hg-dagger"]
    assert [n for n, s in spec.items() if "state" in s.observations] == ["C", "coach", "hg-dagger", "bd-coach", "clic"]
    assert [n for n, s in spec.items() if s.credit_assignment] == ["A", "B", "C", "basic"]
    assert [n for n, s in spec.items() if not s.network] == ["coach"]
    assert [n for n, s in spec.items() if s.absolute] == ["A", "B", "C", "basic"]
    with pytest.raises(ConfigError, match="hg-dagger does not take absolute corrections .*: its teacher gives its own "
                                          "actions already.*they are learnt by A, B, C, basic"):
        spec["hg-dagger"].check_absolute()
    with pytest.raises(ConfigError,
                       match="COACH learns a linear policy .* D-COACH variant \\(A, B, C, basic, bd-coach, clic\\)"):
        spec["coach"].check_observation("image")


def test_a_variant_that_cannot_be_rebuilt_from_a_log_says_why(tmp_path):
    unlogged = VariantSpec("A-unlogged", "variant A, unlogged", "D-COACH", HalfStepAgent.from_spaces,
                           no_replay="its teacher model is not in the log")
    with registered(unlogged):
        with pytest.raises(SessionError, match=r"--variant is A-unlogged \(its teacher model is not in the log\); "
                                               "replay trains variants A, B, C, hg-dagger, basic, coach, bd-coach, "
                                               "clic from"):
            refuse_replay(tmp_path, "A", "A-unlogged")
        refuse_replay(tmp_path, "basic", "hg-dagger")  # a basic session's labels rebuild the others
