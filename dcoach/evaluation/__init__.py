"""Measuring learning the way the paper did, over many sessions: the curves and their measures
(curve, metrics), one record of a variant's figures across sessions (variant_figures), their
spreads with bootstrap intervals (spread), the claims (claims), the plot and table (figure), and
the executors that run the sessions (executor). The commands that use it: tasks.evaluate,
tasks.sweep, tasks.ablation."""

from dcoach.evaluation.executor import Executor, LocalExecutor, Signalled, Stopped
from dcoach.evaluation.metrics import (COST_LEVELS, SMOOTHING_SECONDS, central, effort_figures, minutes_to_95,
                                       minutes_to_level, per_second, summarise_variants, trailing_mean)
from dcoach.evaluation.spread import Spread, bootstrap_interval
from dcoach.evaluation.variant_figures import SessionFigures, VariantRecord, variant_record

__all__ = ["COST_LEVELS", "SMOOTHING_SECONDS", "Executor", "LocalExecutor", "SessionFigures", "Signalled", "Spread",
           "Stopped", "VariantRecord", "bootstrap_interval", "central", "effort_figures", "minutes_to_95",
           "minutes_to_level", "per_second", "summarise_variants", "trailing_mean", "variant_record"]
