"""The task registry: one frozen spec per task, read by every command, the evaluation, replay and
the emulator. Adding a task is one module (its config, task class and env factory) plus one entry
in TASKS.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import gymnasium as gym

from dcoach.arm.env import EnvConfig
from dcoach.arm.suite import PusherConfig, PusherTask, ReacherConfig, ReacherTask
from dcoach.arm.suite import pushing as pusher_module
from dcoach.arm.suite import reaching as reacher_module
from dcoach.car import CarRacingConfig, ExpertConfig
from dcoach.car import env as car_module
from dcoach.duckie import DuckieConfig, DuckieExpertConfig
from dcoach.duckie import env as duckie_module
from dcoach.errors import ConfigError
from dcoach.scoring import METRICS as METRIC_RECORDS, Metric, metric_named
from dcoach.registry.preset_tables import ARM_E_WHY, PAPER_COMMON, PresetValue, check_preset

METRICS = tuple(METRIC_RECORDS)
"""What a task reports: 'cost' (lower is better, the arm's image distance) or 'return' (higher is better)."""

ARM_COACH_DEFAULTS: Mapping[str, Any] = MappingProxyType({"CoachConfig.rbf_dimensions": "3,4,5,6"})
"""The arm tasks' COACH grid: over the four positions of the state (end effector and object x, y),
not the joint angles, so that 5 centres a dimension make 625 features."""

EPSILON_WHY = ("per task: above the error this preset's B settles at on the task's images, so that A freezes "
               "(docs/presets.md#epsilon)")
AE_RATE_WHY = ("per task: at the reference's 3e-3 the reacher's autoencoder collapsed to the mean image; 1e-3, "
               "the authors' earlier code's pre-training rate (docs/presets.md#the-autoencoders-rate)")
CAR_E_WHY = ("per task: the reference code's Car Racing e = 1,1,1 (its config1.ini; the paper gives no e) "
             "(docs/presets.md#e)")
CAR_ACTION_MAPPING_WHY = ("per task: the reference code's: gas and brake are the head's tanh clipped to [0, 1], "
                          "so that e = 1 is one tanh unit (docs/car-racing.md#the-action-mapping)")
CAR_CLOCK_WHY = ("per task: the authors' plots count 20.5 steps a second of their loop "
                 "(docs/evaluation.md#the-time-axis-simulated-minutes-here-wall-clock-minutes-in-the-paper)")
SHIPPED_CAR_TEACHER = Path(car_module.__file__).with_name("teacher_policy.pt")
"""An image policy that D-COACH A learnt from the state-based expert (how it was made and its
return: docs/car-racing.md): the paper's kind of simulated teacher, `--teacher policy`."""
SHIPPED_DUCKIE_TEACHER = Path(duckie_module.__file__).with_name("teacher_policy.pt")
"""The same for Duckie Racing (docs/duckie.md#the-image-teacher)."""

CLUTTERED_EPSILON_TUNED_WHY = ("per scene: the smallest tried that froze A for at least half of 6 of 7 sessions "
                               "on scenes that change every episode (docs/presets.md#the-cluttered-reachers-epsilon)")
CLUTTERED_SHIFT_WHY = ("per scene: the plain reacher's random shift is not measured on scenes that change every "
                       "episode; none until it is (docs/presets.md#the-reachers-tuned-variant)")
CLUTTERED_REPLAY_WHY = ("per scene: the plain reacher's update every step is not measured on scenes that change every "
                        "episode; every 5th until it is (docs/presets.md#the-reachers-tuned-variant)")
CLUTTERED_EPSILON_PAPER_WHY = ("per scene: above the error B settles at when every episode is a new scene "
                               "(docs/presets.md#the-cluttered-reachers-epsilon)")
PUSHER_CLUTTERED_EPSILON_TUNED_WHY = ("per scene: the smallest tried that froze A for at least half of 6 of 7 sessions, "
                                      "at a cost in success rate (docs/presets.md#the-cluttered-pushers-epsilon)")
PUSHER_CLUTTERED_EPSILON_PAPER_WHY = ("per scene: the smallest tried that froze A for at least half of 6 of 7 sessions "
                                      "(docs/presets.md#the-cluttered-pushers-epsilon)")

CAR_EPSILON_WHY = ("per task: the reference code's Car Racing epsilon, on the mean of its last 50 reconstruction "
                   "errors (docs/presets.md#epsilon)")


@dataclass(frozen=True)
class TaskSpec:
    """What the commands need to know of a task."""

    name: str
    """The task's name: `python -m tasks.NAME`, `--task NAME`, and what checkpoints record."""
    summary: str
    """One line on what the task is."""
    env_id: str
    """Its gymnasium id (registered by `register_environments`)."""
    make_env: Callable[..., gym.Env]
    """make_env(config=..., task=..., render_mode=None, backend=None) -> the environment."""
    env_config: type
    """The environment's configuration dataclass (options of the 'environment' group)."""
    task_config: type
    """The task's own configuration dataclass (options of the 'task' group)."""
    make_task: Callable[[Any], Any] | None = None
    """make_task(task_config) -> the arm task alone, for the emulator (None: no emulated world)."""
    option_defaults: Mapping[str, Any] = field(default_factory=dict)
    """The task's own option defaults, by destination ('AgentConfig.error_magnitude': 0.1): its table,
    over the dataclasses' defaults."""
    metric: str = "cost"
    """Which figure the task reports (one of METRICS)."""
    teachers: tuple[str, ...] = ("sim", "keyboard", "policy")
    """The teachers the task offers: sim (its state-based expert), keyboard (a person), policy (an
    image policy's checkpoint as the expert, --teacher policy:PATH)."""
    shipped_teacher: Path | None = None
    """The image policy checkpoint shipped with the package that `--teacher policy`, without a PATH,
    teaches with (None: the task ships none, and policy needs a PATH)."""
    backends: tuple[str, ...] = ("sim", "real")
    """Where it runs: the simulation, and the real arm ('real' brings the device options)."""
    guide: str | None = None
    """The task's own guide, if it has one (named in --help)."""
    key_map: str | None = None
    """--teacher keyboard's key map when none is given: a shipped map's name (None: the arrow keys
    in image axes)."""
    episodic_success: bool = False
    """Whether an episode can end in success (summaries then report success rates)."""
    paper_choices: Mapping[str, PresetValue] = field(default_factory=dict)
    """The paper preset's choices for this task (e, epsilon, ...: what neither the paper nor the
    reference code fixes for every task), each with a one-line why; over `dcoach.registry.preset_tables.PAPER_COMMON`."""
    scene_choices: Mapping[str, Mapping[str, Mapping[str, PresetValue]]] = field(default_factory=dict)
    """Choices that depend on the scene (--scene) as well, by scene, then preset: laid over that
    preset's table when the command line names the scene (epsilon on the cluttered scene)."""

    def preset_table(self, preset: str, scene: str = "plain") -> dict[str, PresetValue]:
        """What preset `preset` lays over the dataclasses' defaults for this task in `scene`: tuned
        is the task's own table (`option_defaults`), paper that with the paper preset's values over it;
        then the scene's own choices for the preset, if it has any."""
        table = {dest: PresetValue(value, "tuned") for dest, value in self.option_defaults.items()}
        if check_preset(preset) == "paper":
            table = {**table, **PAPER_COMMON, **self.paper_choices}
        return {**table, **self.scene_choices.get(scene, {}).get(preset, {})}

    @property
    def measure(self) -> Metric:
        """The metric record of `metric` (`dcoach.scoring`): direction, unit, levels, how a curve is read."""
        return metric_named(self.metric)

    @property
    def higher_is_better(self) -> bool:
        """Whether a larger figure is better (a return) rather than a smaller (a cost)."""
        return self.measure.higher_is_better

    def __post_init__(self) -> None:
        if self.metric not in METRICS:
            raise ConfigError(f"task {self.name}: metric must be one of {', '.join(METRICS)}, got {self.metric!r}")

    @property
    def max_episode_steps(self) -> int:
        """Steps of an episode at the default configuration (the registration's time limit)."""
        return self.env_config().episode_steps


TASKS: Mapping[str, TaskSpec] = MappingProxyType({spec.name: spec for spec in (
    TaskSpec(name="reacher", summary="an object moves over the table; the end effector must stay over it",
             env_id="dcoach/Reacher-v0", make_env=reacher_module.make_env, env_config=EnvConfig,
             task_config=ReacherConfig, make_task=ReacherTask,
             # A with DrQ's 4-pixel shift and a batch update every step, the fastest to learn held
             # out on two seed sets (docs/presets.md#the-reachers-tuned-variant); epsilon at B's
             # settled error, window 50 (docs/presets.md#the-reachers-tuned-epsilon).
             option_defaults={**ARM_COACH_DEFAULTS, "AgentConfig.variant": "A", "AgentConfig.random_shift": 4,
                              "AgentConfig.replay_interval": 1, "AgentConfig.ae_threshold": 0.005,
                              "AgentConfig.ae_window": 50},
             paper_choices={"AgentConfig.error_magnitude": PresetValue(0.3, ARM_E_WHY),
                            "AgentConfig.ae_learning_rate": PresetValue(1e-3, AE_RATE_WHY),
                            "AgentConfig.ae_threshold": PresetValue(0.004, EPSILON_WHY)},
             scene_choices={"cluttered": {
                 "tuned": {"AgentConfig.random_shift": PresetValue(0, CLUTTERED_SHIFT_WHY),
                           "AgentConfig.replay_interval": PresetValue(5, CLUTTERED_REPLAY_WHY),
                           "AgentConfig.ae_threshold": PresetValue(0.016, CLUTTERED_EPSILON_TUNED_WHY)},
                 "paper": {"AgentConfig.ae_threshold": PresetValue(0.0065, CLUTTERED_EPSILON_PAPER_WHY)}}}),
    TaskSpec(name="pusher", summary="push the puck out of the workspace across the image's bottom edge",
             env_id="dcoach/Pusher-v0", make_env=pusher_module.make_env, env_config=EnvConfig,
             task_config=PusherConfig, make_task=PusherTask, episodic_success=PusherTask.episodic_success,
             # each measured against the reacher's value (docs/presets.md#the-pushers-own-values).
             option_defaults={**ARM_COACH_DEFAULTS, "AgentConfig.error_magnitude": 0.1,
                              "AgentConfig.learning_rate": 1.5e-3, "AgentConfig.learning_rate_hold": 0.0,
                              "AgentConfig.learning_rate_half_life": 2000.0, "AgentConfig.learning_rate_floor": 1e-4,
                              "AgentConfig.replay_interval": 10, "NetworkConfig.centred_input": False,
                              "AgentConfig.ae_threshold": 0.008},
             paper_choices={"AgentConfig.error_magnitude": PresetValue(0.1, ARM_E_WHY),
                            "AgentConfig.ae_learning_rate": PresetValue(1e-3, AE_RATE_WHY),
                            "AgentConfig.ae_threshold": PresetValue(0.004, EPSILON_WHY)},
             scene_choices={"cluttered": {
                 "tuned": {"AgentConfig.ae_threshold": PresetValue(0.016, PUSHER_CLUTTERED_EPSILON_TUNED_WHY)},
                 "paper": {"AgentConfig.ae_threshold": PresetValue(0.006, PUSHER_CLUTTERED_EPSILON_PAPER_WHY)}}}),
    TaskSpec(name="car_racing", summary="drive laps of random tracks from a 64x64 grey view (gymnasium's CarRacing-v3)",
             env_id="dcoach/CarRacing-v0", make_env=car_module.make_env, env_config=CarRacingConfig,
             task_config=ExpertConfig, metric="return", backends=("sim",), key_map="car_racing",
             guide="docs/car-racing.md", shipped_teacher=SHIPPED_CAR_TEACHER,
             # e, b and the learning rate's schedule in the car's 50 Hz (docs/presets.md#the-cars-own-values).
             option_defaults={"AgentConfig.error_magnitude": 1.0, "AgentConfig.ae_threshold": 0.004,
                              "AgentConfig.replay_interval": 10, "AgentConfig.learning_rate_hold": 6000.0,
                              "AgentConfig.learning_rate_half_life": 2000.0},
             paper_choices={"AgentConfig.error_magnitude": PresetValue(1.0, CAR_E_WHY),
                            "AgentConfig.ae_threshold": PresetValue(0.0011, CAR_EPSILON_WHY),
                            "NetworkConfig.action_mapping": PresetValue("clipped", CAR_ACTION_MAPPING_WHY),
                            "CarRacingConfig.steps_per_second": PresetValue(20.5, CAR_CLOCK_WHY)}),
    # Duckie Racing: the paper's Car Racing learner (Fig. 5: K = 1000, k = 20, b = 10, N = 8, alpha
    # = 0.6, tau = 0.000015) and e as for the car (the reference's e = 1, half of each action's
    # range). Chosen for learning: epsilon at the 0.0062-0.0094 the tuned B's error ends at after 3
    # minutes (seeds 0-1), so that A freezes late or not at all and learns as B does (the reacher's
    # choice); 0.012, above it, froze A from minute 0.5 and its policy did not drive (held-out return
    # 33-84 alone against B's 43 200-43 500: docs/duckie.md, epsilon).
    TaskSpec(name="duckie", summary="follow the right lane of a loop road from the Duckiebot's 64x64 grey camera view",
             env_id="dcoach/DuckieRacing-v0", make_env=duckie_module.make_env, env_config=DuckieConfig,
             task_config=DuckieExpertConfig, metric="return", backends=("sim",), key_map="duckie",
             guide="docs/duckie.md", shipped_teacher=SHIPPED_DUCKIE_TEACHER,
             option_defaults={"AgentConfig.error_magnitude": 1.0, "AgentConfig.ae_threshold": 0.008,
                              "AgentConfig.buffer_capacity": 1000, "AgentConfig.buffer_min_size": 20,
                              "AgentConfig.replay_interval": 10, "AgentConfig.batch_size": 8,
                              "TeacherConfig.alpha": 0.6, "TeacherConfig.tau": 1.5e-5},
             paper_choices={"AgentConfig.error_magnitude": PresetValue(1.0, CAR_E_WHY),
                            "AgentConfig.ae_threshold": PresetValue(0.0011, CAR_EPSILON_WHY)}),
)})
"""Every task, by name."""


def task_spec(name: str) -> TaskSpec:
    """The spec of task `name`; an unknown name raises ConfigError naming the tasks there are."""
    try:
        return TASKS[name]
    except KeyError:
        raise ConfigError(f"unknown task {name!r}; allowed: {', '.join(TASKS)}") from None


def register_environments() -> None:
    """gymnasium.register every task's environment (again is harmless)."""
    for spec in TASKS.values():
        if spec.env_id not in gym.registry:
            gym.register(id=spec.env_id, entry_point=spec.make_env, max_episode_steps=spec.max_episode_steps)


__all__ = ["ARM_COACH_DEFAULTS", "METRICS", "TASKS", "TaskSpec", "register_environments", "task_spec"]
