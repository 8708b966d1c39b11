"""Measuring learning the way the paper did, over many sessions: the figures (metrics), the plot and
table (figure), and the executors that run the sessions (executor). The commands that use it:
tasks.evaluate."""

from dcoach.evaluation.executor import Executor, LocalExecutor, Signalled, Stopped
from dcoach.evaluation.metrics import (COST_LEVELS, SMOOTHING_SECONDS, central, effort_figures, minutes_to_95,
                                       minutes_to_level, per_second, summarise_variants, trailing_mean)

__all__ = ["COST_LEVELS", "SMOOTHING_SECONDS", "Executor", "LocalExecutor", "Signalled", "Stopped", "central",
           "effort_figures", "minutes_to_95", "minutes_to_level", "per_second", "summarise_variants", "trailing_mean"]
