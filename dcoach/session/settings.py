"""A session's resolved settings: one frozen record of every configuration a session is made of,
produced by one pure function over explicit layers (`resolve_settings`):

    field default < task < preset < scene < what the user gave

each value knowing the layer it came from (`Setting`). A command line is one producer of the user
layer (tasks.teaching_command_line), a sweep point, a study part and a resume are others; the record's
serialised form (`SessionSettings.manifest`) is what a session folder keeps and a worker is given.
"""

from __future__ import annotations

import dataclasses
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dcoach.agent import AgentConfig
from dcoach.coach import CoachConfig
from dcoach.config_io import config_from_dict, config_to_dict, legacy_dict
from dcoach.errors import ConfigError
from dcoach.networks import NetworkConfig
from dcoach.session.config import SessionConfig
from dcoach.session.contract import observation_of
from dcoach.registry import TaskSpec
from dcoach.registry.preset_tables import DEFAULT_PRESET, PAPER_COMMON, check_preset
from dcoach.teachers import TEACHER_PRESETS, TeacherConfig

LAYERS = ("default", "task", "preset", "scene", "observation", "user")
"""The layers a setting's value can come from, the later over the earlier."""

DEFAULT_TEACHER_PRESET = "ideal"


@dataclass(frozen=True)
class Setting:
    """One resolved setting: its value, the layer it came from (one of LAYERS) and, for a preset's
    value, where the preset took it from ('paper', 'reference', 'per task: why', ...)."""

    value: Any
    layer: str
    source: str = ""


def setting_fields(cls: type) -> list[dataclasses.Field]:
    """The fields of configuration dataclass `cls` that are settings of their own (the scalar ones,
    and those whose metadata names a `parse` function): one option each on a command line."""
    hints = typing.get_type_hints(cls)
    return [f for f in dataclasses.fields(cls) if hints[f.name] in (int, float, str, bool) or "parse" in f.metadata]


def config_classes(spec: TaskSpec) -> dict[str, type]:
    """The configuration dataclasses of a session of `spec`, by the name that prefixes their keys
    ('AgentConfig' in 'AgentConfig.replay_interval')."""
    return {cls.__name__: cls for cls in (SessionConfig, AgentConfig, NetworkConfig, CoachConfig, TeacherConfig,
                                          spec.env_config, spec.task_config)}


def setting_keys(spec: TaskSpec) -> list[str]:
    """Every setting's key ('AgentConfig.replay_interval'), in the classes' order."""
    return [f"{name}.{f.name}" for name, cls in config_classes(spec).items() for f in setting_fields(cls)]


@dataclass(frozen=True)
class UserLayer:
    """What the user gave: setting values by key ('AgentConfig.replay_interval': 7), and the
    choices of the layers below them (preset, teacher preset). JSON-ready with `to_dict`."""

    values: Mapping[str, Any] = field(default_factory=dict)
    preset: str | None = None
    """None: not given (the default preset)."""
    teacher_preset: str | None = None
    """None: not given (the ideal teacher)."""

    def over(self, *others: "UserLayer | Mapping[str, Any]") -> "UserLayer":
        """This layer with `others`' values laid over it (a mapping: values only)."""
        values, preset, teacher_preset = dict(self.values), self.preset, self.teacher_preset
        for other in others:
            if isinstance(other, UserLayer):
                values.update(other.values)
                preset, teacher_preset = other.preset or preset, other.teacher_preset or teacher_preset
            else:
                values.update(other)
        return UserLayer(values, preset, teacher_preset)

    def to_dict(self) -> dict[str, Any]:
        return {"values": dict(self.values), "preset": self.preset, "teacher_preset": self.teacher_preset}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "UserLayer":
        return cls(dict(data.get("values", {})), data.get("preset"), data.get("teacher_preset"))


def env_choice(spec: TaskSpec, user: Mapping[str, Any], name: str, fallback: str) -> str:
    """The value of env setting `name` a session of `spec` runs with: the user's, else its env's
    default, else `fallback` (an env without that setting)."""
    key = f"{spec.env_config.__name__}.{name}"
    if key in user:
        return user[key]
    defaults = {f.name: f.default for f in dataclasses.fields(spec.env_config)}
    return defaults.get(name, fallback)


def scene_of(spec: TaskSpec, user: Mapping[str, Any]) -> str:
    """The scene a session of `spec` runs in ('plain' for an env that has no scenes)."""
    return env_choice(spec, user, "scene", "plain")


PIXEL_SETTINGS = {"AgentConfig.random_shift": 0}
"""Settings that act on an image's pixels, with the value a task's or preset's choice gives way to
on a state observation (--obs state), which has none: a value the user gives is theirs, and refused."""
PIXEL_WHY = "per observation: a state observation has no pixels to act on"


def layered_settings(spec: TaskSpec, user: UserLayer) -> dict[str, Setting]:
    """Every setting of a session of `spec` with the layer it came from: the dataclasses' defaults,
    the task's own table, the preset (the paper's common values and the task's choices under
    `paper`; the teacher preset's values), the scene's choices for that preset, `PIXEL_SETTINGS` on
    a state observation, then `user`. Pure: the same layers give the same settings. A key the user
    gives that is no setting raises ConfigError."""
    preset = check_preset(user.preset or DEFAULT_PRESET)
    teacher_preset = user.teacher_preset or DEFAULT_TEACHER_PRESET
    if teacher_preset not in TEACHER_PRESETS:
        raise ConfigError(f"unknown teacher preset {teacher_preset!r}; allowed: {', '.join(TEACHER_PRESETS)}")
    settings = {f"{name}.{f.name}": Setting(f.default, "default")
                for name, cls in config_classes(spec).items() for f in setting_fields(cls)}
    unknown = sorted(set(user.values) - set(settings))
    if unknown:
        raise ConfigError(f"no setting {', '.join(unknown)} for the {spec.name}; its settings are "
                          f"{', '.join(settings)}")
    settings.update({key: Setting(value, "task", "tuned") for key, value in spec.option_defaults.items()})
    if preset == "paper":
        settings.update({key: Setting(entry.value, "preset", entry.source)
                         for key, entry in {**PAPER_COMMON, **spec.paper_choices}.items()})
    settings.update({f"TeacherConfig.{name}": Setting(value, "preset", source)
                     for name, (value, source) in TEACHER_PRESETS[teacher_preset].items()})
    scene = scene_of(spec, user.values)
    settings.update({key: Setting(entry.value, "scene", entry.source)
                     for key, entry in spec.scene_choices.get(scene, {}).get(preset, {}).items()})
    obs = f"{spec.env_config.__name__}.obs"
    if obs in settings and user.values.get(obs, settings[obs].value) == "state":
        settings.update({key: Setting(value, "observation", PIXEL_WHY) for key, value in PIXEL_SETTINGS.items()
                         if settings[key].layer != "default" and settings[key].value != value})
    settings.update({key: Setting(value, "user") for key, value in user.values.items()})
    return settings


@dataclass(frozen=True)
class SessionSettings:
    """Everything a session is made from; kept in its folder (`manifest`) so that --resume
    rebuilds it, and handed to a batch's workers in that form."""

    session: SessionConfig
    agent: AgentConfig
    teacher: TeacherConfig
    env: Any
    task: Any
    agent_seed: int
    teacher_seed: int
    coach: CoachConfig = CoachConfig()
    preset: str = DEFAULT_PRESET
    """The preset whose defaults the settings started from."""
    teacher_policy: dict[str, str] | None = None
    """--teacher policy:PATH: the checkpoint's path and SHA-256 (a resume refuses another)."""
    sources: Mapping[str, Setting] = field(default_factory=dict, compare=False, repr=False)
    """Each setting's layer, by key (empty for settings read back from a folder)."""

    def configs(self) -> dict[str, Any]:
        """The configurations the session is made of, by the name its record keeps each under."""
        return {"agent": self.agent, "teacher": self.teacher, "env": self.env, "task": self.task, "coach": self.coach}

    def resolved(self) -> dict[str, Any]:
        """Every setting the session was made with, as plain values (summaries and folders keep it;
        'teacher_policy' only for a session taught by a policy)."""
        return {**{name: config_to_dict(config) for name, config in self.configs().items()},
                **({"teacher_policy": self.teacher_policy} if self.teacher_policy is not None else {})}

    def manifest(self) -> dict[str, Any]:
        """The record's serialised form (JSON-ready): what session.json keeps (`from_manifest`
        reads it back)."""
        return {"seed": self.session.seed, "agent_seed": self.agent_seed, "teacher_seed": self.teacher_seed,
                "preset": self.preset, "settings": self.resolved(),
                **({"teacher_policy": self.teacher_policy} if self.teacher_policy is not None else {})}

    def comparable(self) -> dict[str, Any]:
        """The record without its seeds: what the sessions of one point of a sweep share."""
        session = {name: value for name, value in config_to_dict(self.session).items() if name != "seed"}
        return {"preset": self.preset, "settings": self.resolved(), "session": session}

    def comparable_as_legacy(self) -> dict[str, Any]:
        """`comparable` with every setting that has a legacy value (`LEGACY_DEFAULTS`) at it: what a
        record made before such a setting existed meant by lacking it."""
        record = self.comparable()
        record["settings"] = {**record["settings"], **{name: legacy_dict(type(config), record["settings"][name])
                                                      for name, config in self.configs().items()}}
        return record

    def to_dict(self) -> dict[str, Any]:
        """The whole record, the session's own configuration too (a worker's form of it)."""
        return {**self.manifest(), "session": config_to_dict(self.session)}

    @classmethod
    def from_dict(cls, spec: TaskSpec, data: Mapping[str, Any]) -> "SessionSettings":
        """`to_dict`'s output read back (ConfigError for one this version cannot read)."""
        return cls.from_manifest(spec, data, config_from_dict(SessionConfig, data["session"]))

    @classmethod
    def from_manifest(cls, spec: TaskSpec, manifest: Mapping[str, Any], session: SessionConfig) -> "SessionSettings":
        """A folder's record read back, with the session configuration `session` (a resume's:
        its seed is the folder's). KeyError, TypeError or ConfigError for a record this version
        cannot read."""
        saved = manifest["settings"]
        return cls(session=dataclasses.replace(session, seed=manifest["seed"]),
                   agent=config_from_dict(AgentConfig, saved["agent"]),
                   teacher=config_from_dict(TeacherConfig, saved["teacher"]),
                   env=config_from_dict(spec.env_config, saved["env"]),
                   task=config_from_dict(spec.task_config, saved["task"]),
                   agent_seed=manifest["agent_seed"], teacher_seed=manifest["teacher_seed"],
                   coach=config_from_dict(CoachConfig, saved.get("coach", {})),
                   preset=manifest.get("preset", DEFAULT_PRESET), teacher_policy=manifest.get("teacher_policy"))

    def config_of(self, name: str) -> Any:
        """The configuration a key's prefix names ('AgentConfig' -> self.agent)."""
        return {"SessionConfig": self.session, "AgentConfig": self.agent, "NetworkConfig": self.agent.network,
                "TeacherConfig": self.teacher, "CoachConfig": self.coach, type(self.env).__name__: self.env,
                type(self.task).__name__: self.task}[name]

    def value(self, key: str) -> Any:
        """The value of setting `key` ('AgentConfig.replay_interval')."""
        owner, name = key.split(".", 1)
        return getattr(self.config_of(owner), name)

    def check(self) -> None:
        """Raise ConfigError for settings that make no sense together."""
        self.agent.spec.check_observation(observation_of(self.env))  # Car Racing: images only
        if self.teacher.absolute:
            self.agent.spec.check_absolute()
            if self.agent.credit_window:
                raise ConfigError("absolute corrections (--teacher-absolute) label the step they are given at; credit "
                                  "assignment (--credit-window) spreads a relative correction over past steps: drop "
                                  "one of them")
        if self.agent.demonstrates and self.agent.demonstration_minutes >= self.session.minutes:
            raise ConfigError(f"the demonstration ({self.agent.demonstration_minutes:g} min) is part of the "
                              f"teacher time (--minutes {self.session.minutes:g}) and must be shorter than it, so "
                              "that corrections follow it")


def resolve_settings(spec: TaskSpec, user: UserLayer) -> SessionSettings:
    """The record of a new session of `spec` over `layered_settings`' layers (the agent's and the
    teacher's seeds drawn from the session's seed). A value its class refuses raises ConfigError."""
    settings = layered_settings(spec, user)

    def config(name: str, **nested: Any) -> Any:
        cls = config_classes(spec)[name]
        return cls(**{f.name: settings[f"{name}.{f.name}"].value for f in setting_fields(cls)}, **nested)
    session = config("SessionConfig")
    rng = np.random.default_rng(session.seed)
    return SessionSettings(session=session, agent=config("AgentConfig", network=config("NetworkConfig")),
                           teacher=config("TeacherConfig"), env=config(spec.env_config.__name__),
                           task=config(spec.task_config.__name__), agent_seed=int(rng.integers(2**31)),
                           teacher_seed=int(rng.integers(2**31)), coach=config("CoachConfig"), preset=user.preset or DEFAULT_PRESET,
                           sources=settings)


def settings_differences(saved: SessionSettings, asked: Mapping[str, Any], keep: tuple[str, ...] = ()) -> list[str]:
    """The keys of `asked` (setting key -> value) whose value differs from `saved`'s, but for those
    in `keep`."""
    return [key for key in asked if key not in keep and saved.value(key) != asked[key]]


__all__ = ["DEFAULT_TEACHER_PRESET", "LAYERS", "SessionSettings", "Setting", "UserLayer", "config_classes",
           "layered_settings", "resolve_settings", "scene_of", "setting_fields", "setting_keys",
           "settings_differences"]
