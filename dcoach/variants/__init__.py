"""The variant registry: every method a session can teach, one `VariantSpec` each (see spec.py).

Importing it registers the shipped variants (builtin.py); `register_variant` adds another.
"""

from dcoach.variants.builtin import LABELS, network_learner, rbf_learner  # registers them
from dcoach.variants.feeds import feed_corrections, feed_labels
from dcoach.variants.spec import (OBSERVATIONS, TEACHER_KINDS, LearnerFactory, OfVariant, Replay, ReplayFeed,
                                  VariantSpec, family, is_variant, names, register_variant, registered,
                                  variant_names, variant_spec)

__all__ = ["LABELS", "OBSERVATIONS", "TEACHER_KINDS", "LearnerFactory", "OfVariant", "Replay", "ReplayFeed",
           "VariantSpec", "family", "feed_corrections", "feed_labels", "is_variant", "names", "network_learner",
           "rbf_learner", "register_variant", "registered", "variant_names", "variant_spec"]
