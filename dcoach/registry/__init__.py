"""The task registry (see registry.py); importing it registers the tasks' gymnasium environments."""

from dcoach.registry.task_specs import ARM_COACH_DEFAULTS, METRICS, TASKS, TaskSpec, register_environments, task_spec

register_environments()

__all__ = ["ARM_COACH_DEFAULTS", "METRICS", "TASKS", "TaskSpec", "register_environments", "task_spec"]
