"""The CLIC repository's models of an imperfect simulated teacher, as pure functions of what the
teacher sees: the difference d = a_teacher - a_agent (A,) in action units, and the noise it drew
for the step.

Source: github.com/clic-webpage/CLIC (commit c73f3e1), src/tools/oracle_feedback.py:
`non_perfect_oracle` (direction noise lines 119-130, its bias line 124, magnitude noise lines
133-137, Gaussian noise lines 141-147), `sample_orthogonal_vector` (lines 4-44), the feedback
threshold and partial feedback of `oracle_feedback_intervention_diff` (lines 359-407) and
`oracle_feedback_HGDagger` (lines 277-330); the defaults in src/config/train_CLIC.yaml (lines 38-44).
`dcoach.teachers.SimulatedTeacher` draws the noise and turns the result into a correction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MAGNITUDE_LOW = 0.001
"""The lower end of the magnitude noise's uniform scale, U(0.001, p) (CLIC oracle_feedback.py line 135)."""


def rotated(difference: np.ndarray, angle: float, towards: np.ndarray) -> np.ndarray:
    """`difference` (A,) rotated by `angle` [rad] in the plane it spans with `towards` (A,), its
    length kept: d cos(angle) + |d| u sin(angle), u the unit part of `towards` orthogonal to d (CLIC:
    `difference * cos(alpha) + sample_orthogonal_vector(difference) * sin(alpha)`). Where no such
    plane exists (d = 0, `towards` along d, A = 1) only the d cos(angle) part remains."""
    difference = np.asarray(difference, dtype=np.float64)
    length = float(np.linalg.norm(difference))
    if length == 0.0:
        return difference.copy()
    along = difference / length
    towards = np.asarray(towards, dtype=np.float64)
    orthogonal = towards - float(np.dot(towards, along)) * along
    size = float(np.linalg.norm(orthogonal))
    turned = difference * np.cos(angle)
    if size > 1e-12 * max(1.0, float(np.linalg.norm(towards))):
        turned = turned + length * np.sin(angle) * orthogonal / size
    return turned


@dataclass(frozen=True)
class TeacherNoise:
    """One step's noise of an imperfect teacher (drawn whether or not it corrects, so that the
    random stream does not depend on the actions)."""

    angle: float = 0.0
    """Direction noise: the rotation [rad] (0: none)."""
    towards: np.ndarray | None = None
    """(A,) a random direction; its part orthogonal to d is where d turns (None: no rotation)."""
    scale: float = 1.0
    """Magnitude noise: the factor on the correction's length (1: none)."""
    action: np.ndarray | None = None
    """(A,) Gaussian noise on the teacher's action, in units of |d| (None: none)."""

    def apply(self, difference: np.ndarray) -> np.ndarray:
        """The difference the teacher acts on (A,): scale * rotated(d) + |d| * action, i.e. the
        noisy teacher action minus the agent's (CLIC `non_perfect_oracle` minus the action)."""
        difference = np.asarray(difference, dtype=np.float64)
        perceived = difference if self.towards is None else rotated(difference, self.angle, self.towards)
        perceived = self.scale * perceived
        if self.action is not None:
            perceived = perceived + float(np.linalg.norm(difference)) * self.action
        return perceived


def largest_group(correction: np.ndarray, groups: tuple[tuple[int, ...], ...]) -> np.ndarray:
    """Partial feedback: a mask (A,) bool of the dimensions of the group in which `correction` (A,)
    is largest (Euclidean); every dimension without groups. A single group is always chosen (CLIC
    picks the larger of the position and rotation groups, or of two arms' groups)."""
    correction = np.asarray(correction, dtype=np.float64)
    if not groups:
        return np.ones(correction.shape, dtype=bool)
    sizes = [float(np.linalg.norm(correction[list(group)])) for group in groups]
    mask = np.zeros(correction.shape, dtype=bool)
    mask[list(groups[int(np.argmax(sizes))])] = True
    return mask


def parse_groups(text: str) -> tuple[tuple[int, ...], ...]:
    """'0|1,2' -> ((0,), (1, 2)): groups of action dimensions, '|' between groups, ',' within;
    '' -> () (no groups: every dimension)."""
    if not text.strip():
        return ()
    try:
        return tuple(tuple(int(part) for part in group.split(",")) for group in text.split("|"))
    except ValueError:
        raise ValueError(f"expected action dimensions as integers, ',' within a group and '|' between groups "
                         f"(e.g. 0|1,2), got {text!r}") from None
