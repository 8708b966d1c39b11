"""The pacer that holds real-time loops to their period: overruns, warnings, and the report."""

import pytest

from dcoach.pacing import WARN_EVERY_SECONDS, Pacer


class FakeClock:
    """A wall clock that moves only when the loop works (`spend`) or the pacer sleeps."""

    def __init__(self):
        self.now = 100.0
        self.slept = []

    def __call__(self) -> float:
        return self.now

    def spend(self, seconds: float) -> None:
        self.now += seconds

    def sleep(self, seconds: float) -> None:
        self.slept.append(seconds)
        self.now += seconds


def pacer_with(clock: FakeClock, warnings: list[str], period: float = 0.1) -> Pacer:
    return Pacer(period, warn=warnings.append, clock=clock, sleep=clock.sleep)


def test_steps_on_time_sleep_the_rest_of_the_period_and_count_no_overrun():
    clock, warnings = FakeClock(), []
    pacer = pacer_with(clock, warnings)
    pacer.restart()
    for work in (0.02, 0.05, 0.09):
        clock.spend(work)
        assert pacer.wait() == 0.0
    assert clock.slept == pytest.approx([0.08, 0.05, 0.01])
    report = pacer.report()
    assert report.overruns == 0 and report.behind_s == 0 and warnings == []
    assert report.realtime_factor == pytest.approx(1.0) and report.worst_step_ms == pytest.approx(90)


def test_a_late_step_is_counted_warned_about_and_not_made_up_by_hurrying_the_next():
    clock, warnings = FakeClock(), []
    pacer = pacer_with(clock, warnings)
    pacer.restart()
    clock.spend(0.25)  # 150 ms past the period
    assert pacer.wait() == pytest.approx(0.15)
    clock.spend(0.03)
    assert pacer.wait() == 0.0 and clock.slept[-1] == pytest.approx(0.07)  # a full period again
    report = pacer.report()
    assert report.overruns == 1 and report.behind_s == pytest.approx(0.15)
    assert report.worst_step_ms == pytest.approx(250)
    assert report.realtime_factor == pytest.approx(0.2 / 0.35)
    assert len(warnings) == 1 and "250 ms" in warnings[0] and "100 ms period" in warnings[0]
    assert "running at x0.40 real time" in warnings[0]  # as of the late step: 0.1 s of schedule in 0.25 s


def test_warnings_come_at_most_every_few_seconds_with_the_count_since_the_last():
    clock, warnings = FakeClock(), []
    pacer = pacer_with(clock, warnings)
    pacer.restart()
    steps = int(2 * WARN_EVERY_SECONDS / 0.2) + 1
    for _ in range(steps):  # every step takes twice its period
        clock.spend(0.2)
        pacer.wait()
    assert pacer.overruns == steps
    assert 2 <= len(warnings) <= 3
    assert warnings[1].startswith(f"falling behind real time: {int(WARN_EVERY_SECONDS / 0.2)} step(s)")
    assert pacer.report().realtime_factor == pytest.approx(0.5)


def test_a_pause_is_not_lateness():
    clock, warnings = FakeClock(), []
    pacer = pacer_with(clock, warnings)
    pacer.restart()
    clock.spend(0.05)
    pacer.wait()
    clock.spend(3.0)  # paused
    pacer.restart()
    clock.spend(0.05)
    assert pacer.wait() == 0.0
    report = pacer.report()
    assert report.overruns == 0 and report.realtime_factor == pytest.approx(1.0)
