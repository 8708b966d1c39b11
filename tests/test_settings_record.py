"""A session's settings as one record: the layering function over its layers (each value with its
source), the record's round trip through its serialised form, and a resume refusing a changed
record in one line."""

import json

import pytest

from dcoach.errors import ConfigError
from dcoach.session.settings import (LAYERS, SessionSettings, Setting, UserLayer, layered_settings, resolve_settings,
                                     setting_keys)
from dcoach.registry import task_spec
from dcoach.registry.preset_tables import PAPER_COMMON
from dcoach.teachers import HUMAN_TEACHER
from tasks.resume_rules import settings_for_resume
from tasks.teaching_command_line import read_command_line


def test_each_layer_lies_over_the_one_below_and_says_so():
    spec = task_spec("reacher")
    scene = spec.scene_choices["cluttered"]["paper"]["AgentConfig.ae_threshold"]
    layered = layered_settings(spec, UserLayer({"EnvConfig.scene": "cluttered", "AgentConfig.learning_rate": 0.002},
                                               preset="paper", teacher_preset="human"))
    assert set(layered) == set(setting_keys(spec))
    assert layered["SessionConfig.progress_seconds"] == Setting(60.0, "default")
    assert layered["CoachConfig.rbf_dimensions"] == Setting("3,4,5,6", "task", "tuned")
    assert layered["AgentConfig.buffer_capacity"] == Setting(1000, "preset", PAPER_COMMON["AgentConfig.buffer_capacity"].source)
    assert layered["TeacherConfig.delay"] == Setting(*HUMAN_TEACHER["delay"][:1], "preset", HUMAN_TEACHER["delay"][1])
    assert layered["AgentConfig.ae_threshold"] == Setting(scene.value, "scene", scene.source)
    # the user's value wins over the paper's learning rate (a preset value) below it
    assert layered["AgentConfig.learning_rate"] == Setting(0.002, "user")
    assert {setting.layer for setting in layered.values()} == set(LAYERS) - {"observation"}  # an image session
    # without the user layer's choices: the tuned preset on the plain table, the ideal teacher
    plain = layered_settings(spec, UserLayer())
    assert plain["AgentConfig.buffer_capacity"].layer == "default" and plain["TeacherConfig.delay"] == Setting(0.0, "default")
    assert plain["AgentConfig.ae_threshold"].layer == "task"


def test_the_layering_is_pure_and_refuses_what_is_no_setting():
    spec = task_spec("pusher")
    user = UserLayer({"AgentConfig.replay_interval": 7}, preset="paper")
    assert layered_settings(spec, user) == layered_settings(spec, user)
    assert dict(user.values) == {"AgentConfig.replay_interval": 7}
    with pytest.raises(ConfigError, match="no setting AgentConfig.nonsense for the pusher"):
        layered_settings(spec, UserLayer({"AgentConfig.nonsense": 1}))
    with pytest.raises(ConfigError, match="unknown preset 'papr'"):
        layered_settings(spec, UserLayer(preset="papr"))
    with pytest.raises(ConfigError, match="seed must be an integer >= 0"):  # the class refuses the value
        resolve_settings(spec, UserLayer({"SessionConfig.seed": -1}))


def test_a_grid_point_gives_its_user_layer_by_the_options_types():
    from dcoach.errors import OptionError
    from tasks.teaching_command_line import user_layer_of
    spec = task_spec("reacher")
    layer = user_layer_of(spec, (("preset", "paper"), ("ae-threshold", "0.007"), ("no-centred-input", "true"),
                                 ("quiet", "false")))
    assert layer == UserLayer({"AgentConfig.ae_threshold": 0.007, "NetworkConfig.centred_input": False,
                               "SessionConfig.quiet": False}, "paper")
    with pytest.raises(OptionError, match="argument --ae-threshold: invalid float value: 'abc'"):
        user_layer_of(spec, (("ae-threshold", "abc"),))
    with pytest.raises(OptionError, match="argument --variant: invalid choice: 'Z'"):
        user_layer_of(spec, (("variant", "Z"),))
    with pytest.raises(OptionError, match="--out is no setting of a reacher session"):
        user_layer_of(spec, (("out", "x"),))


def test_the_command_line_gives_the_user_layer_and_nothing_else():
    request = read_command_line(task_spec("reacher"), ["--teacher", "sim", "--sc", "cluttered", "--no-centred-input",
                                                       "--preset=paper"])
    assert request.user == UserLayer({"EnvConfig.scene": "cluttered", "NetworkConfig.centred_input": False}, "paper")
    assert request.teacher == "sim" and request.out is None and request.device.backend == "sim"


@pytest.mark.parametrize("task", ["reacher", "car_racing"])
def test_a_record_survives_its_serialised_form(task):
    spec = task_spec(task)
    settings = resolve_settings(spec, UserLayer({"SessionConfig.seed": 5, "AgentConfig.variant": "B",
                                                 "SessionConfig.minutes": 3.0}, preset="paper"))
    data = json.loads(json.dumps(settings.to_dict()))
    again = SessionSettings.from_dict(spec, data)
    assert again == settings and again.to_dict() == settings.to_dict()
    assert (again.session.seed, again.session.minutes, again.agent.variant, again.preset) == (5, 3.0, "B", "paper")


def test_a_resume_refuses_a_changed_record_naming_each_setting_that_differs():
    spec = task_spec("reacher")
    manifest = resolve_settings(spec, UserLayer({"AgentConfig.variant": "A"})).manifest()
    user = UserLayer({"AgentConfig.variant": "B", "NetworkConfig.centred_input": False, "SessionConfig.minutes": 20.0})
    with pytest.raises(ConfigError) as refused:
        settings_for_resume(spec, user, manifest)
    message = str(refused.value)
    assert "\n" not in message
    assert "--variant B differs from the session's A; --centred-input False differs from the session's True" in message
    resumed = settings_for_resume(spec, UserLayer({"SessionConfig.minutes": 20.0}), manifest)
    assert resumed.session.minutes == 20.0 and resumed.agent.variant == "A"  # minutes a resume may change


OLD_SWEEP_MANIFEST = {"task": "reacher", "variants": ["A", "home"], "sessions": 2, "minutes": 0.05, "seed": 0,
                      "grid": {"ae-threshold": ["0.005", "0.007"]}, "session_options": ["--scene", "cluttered"],
                      "demonstration_minutes": 2.0, "teacher": "sim", "code_version": "691bab4"}
"""sweep.json as tasks.sweep wrote it before the folders kept their sessions' records."""


def sweep_plan(*argv: str):
    from tasks.jobs import parse_with_session_options
    from tasks.batch import plan_sweep
    from tasks.sweep import build_parser, request_of
    return plan_sweep(request_of(parse_with_session_options(build_parser(), list(argv))), "test")


SWEEP = ("--task", "reacher", "--variants", "A", "home", "--sessions", "2", "--minutes", "0.05",
         "--grid", "ae-threshold=0.005,0.007")


def test_a_sweep_folder_made_before_records_resumes_and_then_keeps_them(tmp_path):
    from dcoach.evaluation.sweep import RECORDS, SweepFolder
    folder = SweepFolder(tmp_path / "sweep")
    assert folder.open(OLD_SWEEP_MANIFEST) is None  # the writer of the old format: what it wrote then
    plan = sweep_plan(*SWEEP, "--out", str(tmp_path / "sweep"), "--", "--scene", "cluttered")
    assert {*plan.manifest[RECORDS]} == {"ae-threshold=0.005/A", "ae-threshold=0.007/A"}  # the taught variants'
    assert folder.open(plan.manifest) is None
    saved = json.loads((tmp_path / "sweep" / "sweep.json").read_text())
    assert saved[RECORDS]["ae-threshold=0.007/A"]["settings"]["agent"]["ae_threshold"] == 0.007
    assert saved[RECORDS]["ae-threshold=0.007/A"]["settings"]["env"]["scene"] == "cluttered"


def test_a_sweep_folder_compares_records_not_option_strings(tmp_path):
    from dcoach.evaluation.sweep import SweepFolder
    out = str(tmp_path / "sweep")
    folder = SweepFolder(tmp_path / "sweep")
    assert folder.open(sweep_plan(*SWEEP, "--out", out, "--", "--scene", "cluttered").manifest) is None
    # the same settings spelt otherwise: the same records, the sweep continues
    assert folder.open(sweep_plan(*SWEEP, "--out", out, "--", "--sc=cluttered", "--ae-window", "50").manifest) is None
    with pytest.raises(ConfigError) as refused:
        folder.open(sweep_plan(*SWEEP, "--out", out, "--", "--scene", "cluttered", "--ae-window", "20").manifest)
    message = str(refused.value)
    assert "\n" not in message and "holds another sweep" in message
    assert "ae-threshold=0.005/A agent.ae_window: the folder has 50, this command 20" in message
    assert "ae-threshold=0.007/A agent.ae_window" in message and "session_options" not in message


def test_an_evaluation_folder_names_the_variant_whose_settings_differ(tmp_path):
    from dcoach.evaluation.sweep import EvaluationFolder
    out = str(tmp_path / "evaluation")
    folder = EvaluationFolder(tmp_path / "evaluation")
    assert folder.open(sweep_plan(*SWEEP[:9], "--out", out).manifest) is None
    with pytest.raises(ConfigError) as refused:
        folder.open(sweep_plan(*SWEEP[:9], "--out", out, "--", "--ae-window", "20").manifest)
    message = str(refused.value)
    assert "holds another evaluation; variant A agent.ae_window: the folder has 50, this command 20" in message
    assert "--force" in message
