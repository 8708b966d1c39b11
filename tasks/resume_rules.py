"""What a resumed session may change: its saved record, with only the settings a resume may
change taken from what the user gave; its teacher policy the one it was taught by; more teacher
time than it holds."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from dcoach.errors import ConfigError, SessionError
from dcoach.policy_teacher import PREFIX, TeacherSource, checkpoint_digest
from dcoach.registry import TaskSpec
from dcoach.session import SessionConfig
from dcoach.session.settings import SessionSettings, UserLayer, resolve_settings, settings_differences
from tasks.teaching_options import option_flag


RESUMABLE_OPTIONS = ("SessionConfig.minutes", "SessionConfig.progress_seconds", "SessionConfig.save_seconds",
                     "SessionConfig.torch_threads", "SessionConfig.quiet", "SessionConfig.final_seconds",
                     "SessionConfig.success_seconds")
"""Settings that a resumed session may change (the others are the session's own, kept from its start)."""


def settings_for_resume(spec: TaskSpec, user: UserLayer, manifest: dict[str, Any]) -> SessionSettings:
    """The saved session's record, with the settings a resume may change taken from `user`. A
    setting given that would change the session's own raises ConfigError naming each that does."""
    session = resolve_settings(spec, UserLayer({k: v for k, v in user.values.items()
                                                if k.startswith("SessionConfig.")})).session
    try:
        settings = SessionSettings.from_manifest(spec, manifest, session)
    except (KeyError, TypeError, ConfigError) as error:
        raise SessionError(f"the session's settings cannot be read by this version: {error}") from error
    if user.teacher_preset is not None and resolve_settings(spec, user).teacher != settings.teacher:
        raise ConfigError(f"--teacher-preset {user.teacher_preset} differs from the session's teacher: a resumed "
                          "session keeps its settings")
    if user.preset is not None and user.preset != settings.preset:
        raise ConfigError(f"--preset {user.preset} differs from the session's {settings.preset}: a resumed session "
                          "keeps its settings")
    differing = settings_differences(settings, user.values, keep=RESUMABLE_OPTIONS)
    if differing:
        said = "; ".join(f"{option_flag(spec, key)} {user.values[key]} differs from the session's "
                         f"{settings.value(key)}" for key in sorted(differing))
        raise ConfigError(f"{said}: a resumed session keeps its settings (it may change only "
                          f"{', '.join(option_flag(spec, key) for key in RESUMABLE_OPTIONS)})")
    return settings


def check_teacher_policy(saved: dict[str, str] | None, teacher: TeacherSource) -> None:
    """A resumed session's teacher policy must be the one it was taught by (ConfigError otherwise)."""
    if saved is None:
        if teacher.kind == "policy":
            raise ConfigError("this session was not taught by a policy: resume it with --teacher sim or keyboard")
        return
    if teacher.kind != "policy":
        raise ConfigError(f"this session was taught by the policy {saved['path']}: resume it with "
                          f"--teacher {PREFIX}{saved['path']}")
    if not teacher.path.is_file() or checkpoint_digest(teacher.path) != saved["sha256"]:
        raise ConfigError(f"--teacher {PREFIX}{teacher.path} is not the checkpoint this session was taught by "
                          f"({saved['path']}, SHA-256 {saved['sha256'][:12]}...)")


def refuse_finished(directory: Path, saved_state: dict | None, config: SessionConfig) -> None:
    """Raise ConfigError if the saved session has `config.minutes` of teacher time already: resuming
    it would run no step."""
    times = (saved_state or {}).get("record", {}).get("time") or []
    if not times:
        return
    period = times[0]  # the end of the first step
    if len(times) >= max(1, round(config.seconds / period)):
        raise ConfigError(f"{directory} holds {times[-1] / 60:.2f} minutes of teacher time already and --minutes "
                          f"{config.minutes:g} asks for no more: nothing to do; give --minutes above "
                          f"{times[-1] / 60:.2f} to continue it")
