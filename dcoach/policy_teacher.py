"""An image policy as the simulated teacher's oracle: the paper's set-up for Car Racing, whose
simulated teacher was a policy that a person had taught with D-COACH.

`--teacher policy:PATH` wraps the task's environment in `PolicyOracle`, so that every step's
info['teacher_action'] is that policy's action on the step's observation instead of the
state-based expert's; the simulated teacher's rule (h = sign(a_teacher - a_agent) with
probability P_h, and its imperfections) and every reference figure (the teacher's cost or return
on the session's episodes) then follow the policy.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np

from dcoach.checkpoint import NETWORK_KIND, Policy, load_policy
from dcoach.errors import CheckpointError, ConfigError

PREFIX = "policy:"
"""--teacher policy:PATH."""


@dataclass(frozen=True)
class TeacherSource:
    """Who teaches: 'sim' (the state-based expert), 'keyboard' (a person) or 'policy' (an image
    policy's checkpoint at `path`)."""

    kind: str
    path: Path | None = None

    @classmethod
    def parse(cls, text: str, allowed: tuple[str, ...], shipped: Path | None = None) -> "TeacherSource":
        """'sim', 'keyboard' or 'policy:PATH', if the task offers that kind (`allowed`); 'policy'
        alone is the task's `shipped` checkpoint, where it ships one."""
        kind, _, path = text.partition(":") if text.startswith(PREFIX) else (text, "", "")
        if kind not in allowed:
            choices = ", ".join(usage(name, shipped) for name in allowed)
            raise ConfigError(f"--teacher {text!r} is not one of this task's teachers: {choices}")
        if kind == "policy" and not path:
            if shipped is None:
                raise ConfigError(f"--teacher {PREFIX}PATH needs the path of a policy checkpoint (a policy.pt); "
                                  "this task ships none to teach with")
            return cls(kind, shipped)
        return cls(kind, Path(path).expanduser().resolve() if path else None)

    @property
    def simulated(self) -> bool:
        """Whether a program teaches (the expert or a policy): no person, so no pacing."""
        return self.kind in ("sim", "policy")


def usage(kind: str, shipped: Path | None = None) -> str:
    """How a teacher kind is written on the command line: 'sim', 'policy:PATH', or
    'policy[:PATH]' where the task ships a policy."""
    if kind != "policy":
        return kind
    return "policy[:PATH]" if shipped is not None else f"{PREFIX}PATH"


def checkpoint_digest(path: Path) -> str:
    """The SHA-256 of a checkpoint file: a resumed session refuses another teacher policy."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


class PolicyOracle(gym.Wrapper):
    """`env` whose info['teacher_action'] is `policy`'s action (A,) on the observation the info
    comes with (at reset and after every step)."""

    def __init__(self, env: gym.Env, policy: Policy):
        super().__init__(env)
        shape = tuple(policy.obs_shape)
        if shape != tuple(env.observation_space.shape):
            raise ConfigError(f"the teacher policy sees observations of shape {shape}; this environment gives "
                              f"{tuple(env.observation_space.shape)}")
        self.policy = policy

    def _teach(self, observation: np.ndarray, info: dict) -> dict:
        info["teacher_action"] = np.asarray(self.policy.act(observation), dtype=np.float32)
        return info

    def reset(self, **kwargs):
        observation, info = self.env.reset(**kwargs)
        return observation, self._teach(observation, info)

    def step(self, action):
        observation, reward, terminated, truncated, info = self.env.step(action)
        return observation, reward, terminated, truncated, self._teach(observation, info)


def load_teacher_policy(path: Path, task: str) -> Policy:
    """The policy of a teacher checkpoint for `task` (CheckpointError names what is wrong)."""
    policy, metadata = load_policy(path, task=task)
    if metadata["kind"] != NETWORK_KIND:
        raise CheckpointError(f"{path} holds a {metadata['kind']} policy; a teacher policy acts on images "
                              "(a D-COACH network)")
    return policy
