"""The presets: what each resolves to for each task, an explicit option over them, and what a
session records of them (summary.json, costs.csv, the session folder)."""

import csv
import json
import re
from pathlib import Path

import numpy as np
import pytest

from dcoach.registry import TASKS, task_spec
from dcoach.registry.preset_tables import PAPER_COMMON, PRESETS
from tasks.jobs import check_session_options
from tasks.presets import NOTES_MARKER, presets_markdown, presets_notes
from dcoach.session.settings import resolve_settings, setting_keys
from tasks.teaching_command_line import read_command_line
from tasks.teach import run_teaching_command

ROOT = Path(__file__).resolve().parents[1]


def settings(task: str, *options: str):
    return resolve_settings(task_spec(task), read_command_line(task_spec(task), ["--teacher", "sim", *options]).user)


@pytest.mark.parametrize("task", list(TASKS))
def test_the_paper_preset_takes_the_papers_values_and_the_reference_codes(task):
    paper = settings(task, "--preset", "paper")
    agent, network, teacher = paper.agent, paper.agent.network, paper.teacher
    assert paper.preset == "paper"
    # The paper's K, k, b, N, alpha and tau.
    assert (agent.buffer_capacity, agent.buffer_min_size, agent.replay_interval, agent.batch_size) == (1000, 20, 10, 8)
    assert (teacher.alpha, teacher.tau) == (0.6, 1.5e-5)
    # The reference code's optimisers at constant learning rates, plain ReLUs on [0, 1] pixels.
    assert agent.optimizer == "reference" and agent.learning_rate == 3e-3 and agent.learning_rate_half_life == 0
    assert network.negative_slope == 0 and not network.centred_input
    assert (agent.ae_window, agent.ae_check_interval) == (50, 0)
    # The per-task choices are the task's own, each with why.
    for dest, entry in task_spec(task).paper_choices.items():
        assert entry.source.startswith("per task: ") and len(entry.source) > 30, dest
    assert "AgentConfig.ae_threshold" in task_spec(task).paper_choices


@pytest.mark.parametrize("task", list(TASKS))
def test_tuned_is_the_default_and_an_explicit_option_wins_over_either_preset(task):
    tuned = settings(task)
    assert tuned.preset == "tuned" and tuned.agent.optimizer == "adam"
    assert tuned.agent.replay_interval == task_spec(task).option_defaults.get("AgentConfig.replay_interval", 5)
    for preset in PRESETS:
        chosen = settings(task, "--preset", preset, "--replay-interval", "7", "--no-centred-input", "--alpha", "0.5")
        assert (chosen.agent.replay_interval, chosen.agent.network.centred_input, chosen.teacher.alpha) == (7, False, 0.5)
    given_first = settings(task, "--replay-interval", "7", "--preset=paper")
    assert given_first.agent.replay_interval == 7 and given_first.agent.optimizer == "reference"


@pytest.mark.parametrize("task", ["reacher", "pusher"])
def test_the_cluttered_scene_has_its_own_epsilon_under_each_preset_and_an_explicit_one_wins(task):
    choices = task_spec(task).scene_choices["cluttered"]
    plain = {preset: settings(task, "--preset", preset).agent.ae_threshold for preset in PRESETS}
    for preset in PRESETS:
        chosen = choices[preset]["AgentConfig.ae_threshold"].value
        assert chosen > plain[preset]  # the changing scene's error settles higher than the plain table's
        for scene in (["--scene", "cluttered"], ["--scene=cluttered"]):
            assert settings(task, "--preset", preset, *scene).agent.ae_threshold == chosen
            assert settings(task, *scene, "--preset", preset, "--ae-threshold", "0.03").agent.ae_threshold == 0.03
        assert settings(task, "--preset", preset, "--scene", "plain").agent.ae_threshold == plain[preset]
    # Only what the scene changes: the rest of the preset stays.
    paper = settings(task, "--preset", "paper", "--scene", "cluttered")
    assert paper.agent.replay_interval == 10 and paper.agent.optimizer == "reference" and paper.env.scene == "cluttered"
    assert paper.agent.learning_rate == settings(task, "--preset", "paper").agent.learning_rate


def test_the_reachers_tuned_default_is_a_with_the_shift_and_the_paper_keeps_neither(capsys):
    tuned, paper = settings("reacher"), settings("reacher", "--preset", "paper")
    assert (tuned.agent.variant, tuned.agent.random_shift, tuned.agent.replay_interval) == ("A", 4, 1)
    assert (paper.agent.variant, paper.agent.random_shift, paper.agent.replay_interval) == ("A", 0, 10)
    cluttered = settings("reacher", "--scene", "cluttered").agent  # not measured there: as before
    assert (cluttered.random_shift, cluttered.replay_interval) == (0, 5)
    assert settings("reacher", "--variant", "C").agent.random_shift == 4  # the shift is the encoder's, any variant
    assert {settings(task).agent.random_shift for task in TASKS if task != "reacher"} == {0}
    # A state observation has no pixels: the preset's shift gives way, the user's own is refused.
    state = settings("reacher", "--obs", "state", "--variant", "C")
    assert state.agent.random_shift == 0 and state.sources["AgentConfig.random_shift"].layer == "observation"
    assert "no pixels" in state.sources["AgentConfig.random_shift"].source
    with pytest.raises(SystemExit) as stop:
        run_teaching_command("reacher", ["--teacher", "sim", "--obs", "state", "--variant", "C", "--random-shift", "4"])
    assert stop.value.code == 2 and "state observations have no pixels to shift" in capsys.readouterr().err


@pytest.mark.parametrize(("options", "refused"), [
    (["--variant", "C", "--ae-threshold", "0.01"], "--ae-threshold: variant C (--variant) has no "
                                                   "autoencoder, so it would change nothing"),
    (["--variant", "B", "--ae-check-interval", "40"], "--ae-check-interval: variant B (--variant) has no freezing rule"),
    (["--variant", "basic", "--ae-threshold", "0.01"], "--ae-threshold: variant basic (--variant) has no freezing rule")])
def test_an_option_the_sessions_variant_does_not_have_is_refused(options, refused, capsys):
    with pytest.raises(SystemExit) as stop:
        run_teaching_command("reacher", ["--teacher", "sim", *options])
    assert stop.value.code == 2 and refused in capsys.readouterr().err


def test_a_bad_preset_is_refused_naming_the_presets(capsys):
    with pytest.raises(SystemExit) as stop:
        run_teaching_command("reacher", ["--teacher", "sim", "--preset", "papr"])
    assert stop.value.code == 2
    assert "argument --preset: invalid choice: 'papr' (choose from 'tuned', 'paper')" in capsys.readouterr().err


def test_evaluate_and_sweep_pass_their_preset_to_every_session():
    from tasks.evaluate import main as evaluate_main  # noqa: F401  (the option exists on both commands)
    from tasks.jobs import parse_with_session_options
    from tasks.sweep import build_parser
    args = parse_with_session_options(build_parser(), ["--task", "pusher", "--out", "x", "--preset", "paper", "--",
                                                       "--error-magnitude", "0.2"])
    assert args.session_options == ["--preset", "paper", "--error-magnitude", "0.2"]
    check_session_options("pusher", ["A", "C"], args.session_options)


def test_a_paper_session_records_and_prints_its_preset_settings_and_freezing(tmp_path, capsys):
    folder = tmp_path / "session"
    summary = run_teaching_command("reacher", [
        "--teacher", "sim", "--torch-threads", "1", "--preset", "paper", "--minutes", "0.3",
        "--ae-threshold", "1.0", "--ae-window", "5", "--credit-window", "0.65", "--credit-start", "0.25",
        "--session", str(folder)]).to_dict()
    assert ("[reacher A seed 0] ran: preset paper, variant A, encoder frozen while the mean reconstruction error of "
            "the last 5 batch updates is below epsilon 1 (decided after every batch update), a batch update every 10 steps, "
            "each correction credited to the steps 0.25-0.65 s before it") in capsys.readouterr().out
    written = json.loads((folder / "summary.json").read_text())
    assert written["preset"] == "paper" and written["agent_config"]["replay_interval"] == 10
    assert written["settings"]["agent"]["optimizer"] == "reference" and written["settings"]["teacher"]["tau"] == 1.5e-5
    manifest = json.loads((folder / "session.json").read_text())
    assert manifest["preset"] == "paper" and manifest["settings"] == written["settings"]
    with open(folder / "costs.csv") as stream:
        frozen = np.array([int(row["frozen"]) for row in csv.DictReader(stream)])
    # Any error is under epsilon 1.0: frozen once five batch updates have been measured, never unfrozen.
    assert frozen[-1] == 1 and summary["unfreezes"] == 0 and summary["freezes"] == 1
    assert summary["frozen_fraction"] == pytest.approx(frozen.mean())
    first = int(np.argmax(frozen))
    assert summary["first_frozen_minutes"] == pytest.approx((first + 1) * 0.1 / 60)
    assert 0 < first < 60
    with pytest.raises(SystemExit):  # a resume keeps its preset
        run_teaching_command("reacher", ["--teacher", "sim", "--resume", str(folder), "--preset", "tuned"])


def test_docs_presets_md_is_current():
    text = (ROOT / "docs" / "presets.md").read_text()
    notes = presets_notes(text)
    assert notes.startswith(NOTES_MARKER) and "## Why these values" in notes
    assert text == presets_markdown() + "\n" + notes, \
        "docs/presets.md's tables are stale: python -m tasks.presets --write"


def test_every_reason_links_to_where_its_measurement_is():
    """Each reason a preset gives is one line and names the docs section that holds its
    measurements (docs/FILE.md#anchor), and that section exists."""
    def anchors(name: str) -> set[str]:
        return {re.sub(r"[^a-z0-9 -]", "", line.lstrip("#").strip().lower()).replace(" ", "-")
                for line in (ROOT / "docs" / f"{name}.md").read_text().splitlines() if line.startswith("#")}
    for spec in TASKS.values():
        entries = [*spec.paper_choices.values(),
                   *(entry for by_preset in spec.scene_choices.values() for table in by_preset.values()
                     for entry in table.values())]
        for entry in entries:
            assert len(entry.source) <= 200, entry.source
            link = re.search(r"docs/([a-z-]+)\.md#([a-z0-9-]+)", entry.source)
            assert link, f"{spec.name}: no docs link in {entry.source!r}"
            assert link.group(2) in anchors(link.group(1)), \
                f"{spec.name}: docs/{link.group(1)}.md has no section #{link.group(2)}"


def test_every_paper_setting_names_a_real_option():
    for task in TASKS:
        dests = set(setting_keys(task_spec(task)))
        for dest in {**PAPER_COMMON, **task_spec(task).paper_choices}:
            assert dest in dests, dest


def test_the_human_teacher_preset_sets_its_values_and_an_explicit_option_wins():
    from dcoach.teachers import HUMAN_TEACHER
    human = settings("reacher", "--teacher-preset", "human").teacher
    assert all(getattr(human, name) == value for name, (value, _) in HUMAN_TEACHER.items())
    assert all(len(source) > 20 for _, source in HUMAN_TEACHER.values())  # each value says where it comes from
    assert settings("reacher", "--teacher-preset", "human", "--teacher-delay", "0.2").teacher.delay == 0.2
    assert settings("reacher").teacher.delay == 0 and not settings("reacher").teacher.one_dimension


def test_the_options_that_choose_defaults_are_read_wherever_they_stand():
    from dcoach.teachers import HUMAN_TEACHER
    # --teacher after --teacher-preset is not an abbreviation of it.
    resolved = settings("reacher", "--teacher-preset", "human", "--teacher", "sim", "--sc", "cluttered")
    teacher, agent = resolved.teacher, resolved.agent
    assert all(getattr(teacher, name) == value for name, (value, _) in HUMAN_TEACHER.items())
    assert agent.ae_threshold == task_spec("reacher").scene_choices["cluttered"]["tuned"]["AgentConfig.ae_threshold"].value


def test_an_option_that_chooses_defaults_without_its_value_gets_the_commands_own_error(capsys):
    with pytest.raises(SystemExit) as stop:
        run_teaching_command("reacher", ["--teacher", "sim", "--scene"])
    assert stop.value.code == 2
    error = capsys.readouterr().err
    assert "python -m tasks.reacher" in error and "argument --scene: expected one argument" in error
