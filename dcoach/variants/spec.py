"""What a variant is: one frozen `VariantSpec` per method a session can teach, and the registry of them.

The session loop, the checks of a session's settings, replay, the summaries and the batch jobs ask
a variant's spec what it does (does it train the autoencoder, freeze, open with a demonstration,
let the teacher take over, learn on states, how is it rebuilt from a log), never its name.
A method is one module (its learner) plus one entry (`register_variant`): docs/architecture.md.

This module imports no learner: a spec names its learner by a factory that imports it when called,
so that the learner's own configuration (`dcoach.agent.AgentConfig`) can look its variant up here.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

from dcoach.errors import ConfigError

if TYPE_CHECKING:
    import numpy as np

    from dcoach.learners import Agent

LearnerFactory = Callable[..., "Agent"]
"""factory(observation_space: gym.spaces.Box, action_space: gym.spaces.Box, config: AgentConfig,
coach: CoachConfig, seed: int) -> Agent: a fresh learner of the variant for those spaces (images
(H, W, C) or states (D,); actions within the Box's bounds)."""

ReplayFeed = Callable[["Agent", Mapping[str, "np.ndarray"], int, bool], int]
"""feed(agent, corrections, agent_steps, credited) -> corrections fed: a session's corrections log
(columns of `dcoach.session.store`: agent_step, image, action, h, label, weight) fed to a fresh
learner step by step for agent_steps steps; `credited`: the session assigned credit."""

OBSERVATIONS = ("image", "state")
"""The observations a learner can be taught on (`EnvConfig.obs`)."""

TEACHER_KINDS = ("sim", "keyboard", "policy")
"""Who can teach a session (--teacher): the simulated teacher, a person, an image policy as the
simulated teacher's expert."""

STATE_REFUSAL = ("variant {name} trains an image autoencoder, which a state observation does not have; on --obs "
                 "state use one of {state}")
"""Why an image-only variant refuses states ({name}, {state}: the variants that learn on states)."""


@dataclass(frozen=True)
class Replay:
    """How `tasks.replay` rebuilds a variant's policy from a session's corrections log."""

    learns_from: str
    """What of the log the learner learns: 'labels' (clip(a + e h), or the teacher's own actions
    under HG-DAgger) or 'h' (the corrections themselves, with the actions they corrected). A
    session replays into the variants that learn from what its own variant learnt from."""
    feed: ReplayFeed
    """Feeds the log to a fresh learner (`dcoach.variants.feeds`)."""
    why: str = ""
    """For a variant that learns from other than labels: what it learns from, in words (for the
    refusal of a replay across)."""


@dataclass(frozen=True)
class VariantSpec:
    """One method a session can teach: `--variant NAME` and everything the code asks of it."""

    name: str
    """What --variant takes (and summaries, folders and sweeps record)."""
    title: str
    """The method's name in messages: 'basic D-COACH', 'COACH', 'HG-DAgger'."""
    family: str
    """'D-COACH' for the paper's variants and what derives from them; messages list a family."""
    learner: LearnerFactory
    """Makes the learner (see LearnerFactory)."""
    network: bool = True
    """Whether the learner is the D-COACH network (`DCoachAgent` or a subclass)."""
    observations: tuple[str, ...] = ("image",)
    """What it can learn on: images, states or both."""
    uses_autoencoder: bool = False
    """Whether its batch updates train the autoencoder cost beside the policy's."""
    freezes: bool = False
    """Whether the encoder may freeze while the autoencoder reconstructs well (under epsilon > 0)."""
    demonstrates: bool = False
    """Whether a session opens with a demonstration whose images pre-train the autoencoder."""
    intervenes: bool = False
    """Whether the teacher takes over instead of correcting, its actions learnt as labels."""
    keeps_every_label: bool = False
    """Whether its buffer keeps every label of a session (a dataset, not a FIFO of K pairs)."""
    credit_assignment: bool = False
    """Whether it takes credit assignment (--credit-window)."""
    learning_rate: str = "learning_rate"
    """The AgentConfig field that gives its learning rate at step 0."""
    teachers: tuple[str, ...] = TEACHER_KINDS
    """Who may teach it (--teacher kinds)."""
    absolute: bool = False
    """Whether it learns from absolute corrections (--teacher-absolute: the teacher's action as
    the label of the step, in place of clip(a + e h))."""
    no_absolute: str = ""
    """Why a variant without `absolute` does not take them (the refusal's reason)."""
    batch_observation: str | None = None
    """The observation its sessions in a batch (tasks.evaluate, tasks.sweep) learn on; None: the task's."""
    replay: Replay | None = None
    """How replay rebuilds it; None: it cannot (`no_replay` says why)."""
    no_replay: str = ""
    """Why a variant without `replay` cannot be rebuilt from a log."""
    refusals: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({"state": STATE_REFUSAL}))
    """Per observation it does not learn on, why ({name}, {state}, {image}, {dcoach}: the variant,
    the variants that learn on states, on images, the D-COACH variants)."""
    summary: str = ""
    """One line on the method (docs, listings)."""

    def __post_init__(self) -> None:
        unknown = set(self.observations) - set(OBSERVATIONS) or set(self.teachers) - set(TEACHER_KINDS)
        if not self.name or not self.observations or unknown:
            raise ConfigError(f"variant {self.name!r}: a name, observations among {', '.join(OBSERVATIONS)} and "
                              f"teachers among {', '.join(TEACHER_KINDS)} are needed, got {sorted(unknown) or '-'}")
        if self.replay is not None and self.replay.learns_from not in ("labels", "h"):
            raise ConfigError(f"variant {self.name}: replay learns from 'labels' or 'h', got "
                              f"{self.replay.learns_from!r}")

    def check_observation(self, observation: str) -> None:
        """ConfigError unless it can learn on `observation` ('image' or 'state')."""
        if observation in self.observations:
            return
        template = self.refusals.get(observation, "variant {name} learns on " + " or ".join(self.observations)
                                     + f" observations, not {observation}s")
        raise ConfigError(template.format(name=self.name, state=", ".join(names(lambda s: "state" in s.observations)),
                                          image=", ".join(names(lambda s: "image" in s.observations)),
                                          dcoach=", ".join(family("D-COACH"))))

    def check_absolute(self) -> None:
        """ConfigError unless it learns from absolute corrections (--teacher-absolute)."""
        if not self.absolute:
            reason = self.no_absolute or f"{self.title} learns from relative corrections h"
            raise ConfigError(f"variant {self.name} does not take absolute corrections (--teacher-absolute): {reason}; "
                              f"they are learnt by {', '.join(names(lambda spec: spec.absolute))}")

    def check_teacher(self, kind: str) -> None:
        """ConfigError unless a teacher of `kind` (--teacher sim, keyboard, policy) can teach it."""
        if kind not in self.teachers:
            raise ConfigError(f"variant {self.name} cannot be taught by --teacher {kind}; it takes "
                              f"{', '.join(self.teachers)}")


_REGISTRY: dict[str, VariantSpec] = {}


def register_variant(spec: VariantSpec) -> VariantSpec:
    """Add `spec` to the variants every command offers; ConfigError if its name is taken."""
    if spec.name in _REGISTRY:
        raise ConfigError(f"variant {spec.name!r} is registered already")
    _REGISTRY[spec.name] = spec
    return spec


@contextlib.contextmanager
def registered(spec: VariantSpec) -> Iterator[VariantSpec]:
    """Within the block, `spec` is a registered variant (for a test, or a script's own method)."""
    register_variant(spec)
    try:
        yield spec
    finally:
        del _REGISTRY[spec.name]


def variant_spec(name: str) -> VariantSpec:
    """The spec of variant `name`; ConfigError naming the variants if there is none."""
    spec = _REGISTRY.get(name)
    if spec is None:
        raise ConfigError(f"unknown variant {name!r}; allowed: {', '.join(_REGISTRY)}")
    return spec


class OfVariant:
    """What a learner's settings (`AgentConfig`, `CoachConfig`) read of their variant's spec: a
    mixin for a class with a `variant` name."""

    variant: str

    @property
    def spec(self) -> VariantSpec:
        """The variant's spec: what it trains, whether it freezes, demonstrates, lets the teacher take over."""
        return variant_spec(self.variant)

    @property
    def uses_autoencoder(self) -> bool:
        """Whether the autoencoder cost is trained (variants A and B)."""
        return self.spec.uses_autoencoder

    @property
    def demonstrates(self) -> bool:
        """Whether a session opens with a demonstration (basic D-COACH)."""
        return self.spec.demonstrates

    @property
    def intervenes(self) -> bool:
        """Whether the teacher takes over instead of correcting (HG-DAgger)."""
        return self.spec.intervenes


def variant_names() -> tuple[str, ...]:
    """Every registered variant, in the order they were registered."""
    return tuple(_REGISTRY)


def is_variant(name: Any) -> bool:
    """Whether `name` is a registered variant's (a baseline's, or None, is not)."""
    return name in _REGISTRY


def names(where: Callable[[VariantSpec], bool]) -> tuple[str, ...]:
    """The registered variants whose spec satisfies `where`, in registration order."""
    return tuple(name for name, spec in _REGISTRY.items() if where(spec))


def family(which: str) -> tuple[str, ...]:
    """The variants of one family ('D-COACH', ...)."""
    return names(lambda spec: spec.family == which)
