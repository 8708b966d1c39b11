"""The variants the testbed ships: the paper's ablation A, B, C, basic D-COACH, COACH, HG-DAgger, and the
method's successors BD-COACH and CLIC."""

from __future__ import annotations

from types import MappingProxyType
from typing import TYPE_CHECKING

from dcoach.variants.feeds import feed_corrections, feed_labels
from dcoach.variants.spec import Replay, VariantSpec, register_variant

if TYPE_CHECKING:
    from dcoach.learners import Agent


def network_learner(*args, **kwargs) -> "Agent":
    """The D-COACH network, `dcoach.agent.DCoachAgent.from_spaces` (imported when first called)."""
    from dcoach.agent import DCoachAgent
    return DCoachAgent.from_spaces(*args, **kwargs)


def rbf_learner(*args, **kwargs) -> "Agent":
    """COACH's RBF policy, `dcoach.coach.CoachAgent.from_spaces` (imported when first called)."""
    from dcoach.coach import CoachAgent
    return CoachAgent.from_spaces(*args, **kwargs)


def bd_coach_learner(*args, **kwargs) -> "Agent":
    """BD-COACH, `dcoach.bd_coach.BDCoachAgent.from_spaces` (imported when first called)."""
    from dcoach.bd_coach import BDCoachAgent
    return BDCoachAgent.from_spaces(*args, **kwargs)


def clic_learner(*args, **kwargs) -> "Agent":
    """CLIC-Explicit, `dcoach.clic.CLICAgent.from_spaces` (imported when first called)."""
    from dcoach.clic import CLICAgent
    return CLICAgent.from_spaces(*args, **kwargs)


LABELS = Replay("labels", feed_labels)
"""Rebuilt from the log's labels."""

register_variant(VariantSpec(
    "A", "variant A", "D-COACH", network_learner, uses_autoencoder=True, freezes=True, credit_assignment=True,
    absolute=True, replay=LABELS, summary="policy and autoencoder costs, the encoder frozen while the autoencoder reconstructs "
                           "well (the full method)"))
register_variant(VariantSpec(
    "B", "variant B", "D-COACH", network_learner, uses_autoencoder=True, credit_assignment=True, absolute=True,
    replay=LABELS,
    summary="policy and autoencoder costs, never frozen"))
register_variant(VariantSpec(
    "C", "variant C", "D-COACH", network_learner, observations=("image", "state"), credit_assignment=True,
    absolute=True, replay=LABELS, summary="the policy cost alone"))
register_variant(VariantSpec(
    "basic", "basic D-COACH", "D-COACH", network_learner, demonstrates=True, credit_assignment=True, absolute=True,
    learning_rate="basic_learning_rate", replay=LABELS,
    summary="a demonstration, the autoencoder pre-trained on its images, then the head alone"))
register_variant(VariantSpec(
    "coach", "COACH", "COACH", rbf_learner, network=False, observations=("state",), batch_observation="state",
    replay=Replay("h", feed_corrections, why="COACH learns from h on its RBF features"),
    no_absolute="COACH's update moves its weights along h on its RBF features; it has no label to take",
    refusals=MappingProxyType({"image": "COACH learns a linear policy over radial basis functions of a "
                                        "low-dimensional state, not of images: use --obs state with --variant coach, "
                                        "or a D-COACH variant ({dcoach}) on images"}),
    summary="the original COACH: a linear policy over RBF features of the state"))
register_variant(VariantSpec(
    "hg-dagger", "HG-DAgger", "HG-DAgger", network_learner, observations=("image", "state"), intervenes=True,
    keeps_every_label=True, replay=LABELS,
    no_absolute="its teacher gives its own actions already, by taking over (--teacher-takeover, --teacher-handback)",
    summary="the teacher takes over while the agent strays; the network learns its actions (Kelly et al. 2019)"))
register_variant(VariantSpec(
    "bd-coach", "BD-COACH", "D-COACH", bd_coach_learner, observations=("image", "state"),
    replay=Replay("h", feed_corrections, why="BD-COACH and CLIC learn from h and the actions it corrected"),
    summary="a learned model of the teacher's h relabels the replayed images as pi(o) + e H(o, pi(o))"))
register_variant(VariantSpec(
    "clic", "CLIC", "D-COACH", clic_learner, observations=("image", "state"),
    replay=Replay("h", feed_corrections, why="BD-COACH and CLIC learn from h and the actions it corrected"),
    summary="CLIC-Explicit: the policy pulled into the set of actions each correction marks as desired "
            "(Li et al. 2025)"))
