"""Holding a loop to a real-time period, counting the periods it overran and saying so.

Every real-time loop uses one `Pacer`: the keyboard teacher's session (paced by the session loop)
and the real arm (paced by its backend, between sending the goals and reading the world), so that
both count overruns the same way, warn on the screen while they fall behind, and report how far
behind they ran.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Protocol, runtime_checkable

WARN_EVERY_SECONDS = 5.0
"""At most one warning about falling behind in this much wall time [s]."""


def warn_on_stderr(message: str) -> None:
    """The warning on a line of its own: on a terminal it replaces the line a status may hold
    (redrawn at its next update), elsewhere it follows the previous line without a blank one."""
    prefix = "\r\x1b[K" if sys.stderr.isatty() else ""
    print(f"{prefix}{message}", file=sys.stderr, flush=True)


@dataclass(frozen=True)
class PacingReport:
    """How a paced loop kept its period (summary.json's `pacing`)."""

    period_ms: float
    """The period the loop was held to [ms]."""
    steps: int
    """Periods waited for."""
    overruns: int
    """Periods whose work took longer than the period (the loop was late at their end)."""
    worst_step_ms: float
    """The longest time between two waits [ms]."""
    behind_s: float
    """How far the loop fell behind its schedule in all: wall time minus steps x period [s]."""
    realtime_factor: float
    """Periods' worth of time per wall second (1.0: on schedule; 0.5: the world driven at half rate)."""

    def to_dict(self) -> dict[str, float | int]:
        return asdict(self)


class Pacer:
    """Holds the iterations of a loop to `period` [s] of wall time.

    `wait()` at the end of each iteration sleeps until the period is up. An iteration that ran past
    it is an overrun: counted, warned about through `warn` (at most every WARN_EVERY_SECONDS, with
    the count since the last warning), and the schedule starts again from now: lost time is not
    made up by hurrying the next periods, as a robot must not be.
    """

    def __init__(self, period: float, warn: Callable[[str], None] | None = warn_on_stderr,
                 clock: Callable[[], float] = time.monotonic, sleep: Callable[[float], None] = time.sleep):
        if not period > 0:
            raise ValueError(f"period must be > 0 s, got {period}")
        self.period = period
        self.warn = warn
        self.clock = clock
        self.sleep = sleep
        self.steps = 0
        self.overruns = 0
        self.worst_seconds = 0.0
        self.behind_seconds = 0.0
        self._start: float | None = None
        self._deadline: float | None = None
        self._last: float | None = None
        self._paused_seconds = 0.0
        self._last_warning = -float("inf")
        self._unwarned = 0
        self._unwarned_worst = 0.0

    def restart(self) -> None:
        """Start the schedule afresh from now (after a pause, a reset or a resume): the time
        before is not counted as lateness."""
        now = self.clock()
        if self._start is None:
            self._start = now
        elif self._last is not None:
            self._paused_seconds += now - self._last
        self._deadline = now + self.period
        self._last = now

    def wait(self) -> float:
        """Sleep until the end of the current period; the lateness [s] if it had already ended (0 on time)."""
        if self._deadline is None:
            self.restart()
        now = self.clock()
        self.steps += 1
        self.worst_seconds = max(self.worst_seconds, now - self._last)
        late = now - self._deadline
        if late > 0:
            self.overruns += 1
            self.behind_seconds += late
            step_seconds = now - self._last
            self._deadline = now + self.period
            self._last = now
            self._report(now, step_seconds)
            return late
        self.sleep(-late)
        self._last = self._deadline
        self._deadline += self.period
        return 0.0

    def _report(self, now: float, step_seconds: float) -> None:
        self._unwarned += 1
        self._unwarned_worst = max(self._unwarned_worst, step_seconds)
        if self.warn is None or now - self._last_warning < WARN_EVERY_SECONDS:
            return
        factor = self.report().realtime_factor
        self.warn(f"falling behind real time: {self._unwarned} step(s) overran the {1e3 * self.period:.0f} ms period "
                  f"(longest {1e3 * self._unwarned_worst:.0f} ms), {self.overruns} in all; running at "
                  f"x{factor:.2f} real time. Other work on the machine slows it (so do --torch-threads above 1).")
        self._last_warning = now
        self._unwarned, self._unwarned_worst = 0, 0.0

    def report(self) -> PacingReport:
        wall = (self._last - self._start - self._paused_seconds) if self._start is not None else 0.0
        nominal = self.steps * self.period
        return PacingReport(period_ms=1e3 * self.period, steps=self.steps, overruns=self.overruns,
                            worst_step_ms=1e3 * self.worst_seconds, behind_s=self.behind_seconds,
                            realtime_factor=nominal / wall if wall > 0 else 1.0)


@runtime_checkable
class SelfPaced(Protocol):
    """An environment that may take real time of its own (a real arm): when `paces_itself`, each
    step waits for the control period on `pacer` (made at its first step), and a session loop
    must not pace it again. A simulated environment answers False and None."""

    @property
    def paces_itself(self) -> bool: ...

    @property
    def pacer(self) -> Pacer | None: ...


__all__ = ["Pacer", "PacingReport", "SelfPaced", "WARN_EVERY_SECONDS", "warn_on_stderr"]
