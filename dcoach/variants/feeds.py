"""How a fresh learner is fed a session's corrections log, step by step, to rebuild its policy
(`Replay.feed`): from the labels, or from the corrections h themselves.

The log's columns (`dcoach.session.store`): agent_step (n,), image (n, ...), action (n, A),
h (n, A), label (n, A), weight (n,); a correction given to several steps (credit assignment) has
a row per step, all at its agent step.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from dcoach.learners import Agent, LabelLearner


def rows_by_step(corrections: Mapping[str, np.ndarray]) -> dict[int, list[int]]:
    """agent step -> the log's rows given at it."""
    by_step: dict[int, list[int]] = {}
    for index, step in enumerate(corrections.get("agent_step", [])):
        by_step.setdefault(int(step), []).append(index)
    return by_step


def feed_labels(agent: "LabelLearner", corrections: Mapping[str, np.ndarray], agent_steps: int,
                credited: bool = False) -> int:
    """Each logged label at its step, with the batch updates of the uncorrected steps between them,
    as Algorithm 2 had them; `credited`: each correction's rows (the steps it was given to, with
    their weights) are learnt together. Returns the number of corrections fed."""
    by_step = rows_by_step(corrections)
    for step in range(agent_steps):
        rows = by_step.get(step)
        if rows is None:
            agent.learn_from_label(None, None)
        elif credited:
            agent.learn_from_labels(corrections["image"][rows], corrections["label"][rows], corrections["weight"][rows])
        else:
            agent.learn_from_label(corrections["image"][rows[0]], corrections["label"][rows[0]])
    return len(by_step)


def feed_corrections(agent: "Agent", corrections: Mapping[str, np.ndarray], agent_steps: int,
                     credited: bool = False) -> int:
    """Each logged correction's h on its observation and action (COACH learns from h); an
    uncorrected step (h = 0) learns nothing, its observation unused. Credit assignment is not
    built for such a learner (`credited` is ignored). Returns the number of corrections fed."""
    del credited
    by_step = rows_by_step(corrections)
    idle_observation = np.zeros(agent.obs_shape, dtype=np.float32)
    idle = np.zeros(agent.action_size, dtype=np.float32)
    for step in range(agent_steps):
        rows = by_step.get(step)
        if rows is None:
            agent.learn(idle_observation, idle, idle)
        else:
            row = rows[0]
            agent.learn(corrections["image"][row], corrections["action"][row], corrections["h"][row])
    return len(by_step)
