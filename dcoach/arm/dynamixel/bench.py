"""Servos on a bench: a chain of XM430-W350s with nothing on their horns, on a pty, at their
factory settings unless told otherwise. Each shaft turns toward where its servo drives it, no
faster than the servo's velocity limit (or profile velocity); a shaft without torque stays put.

For developing against the servos alone (ROBOTIS's example programs spin a horn through a
whole turn, or many, which the arm's joints cannot): `python -m tasks.emulate --bench`.
"""

from __future__ import annotations

import threading
import time

import numpy as np

from dcoach.arm.dynamixel.pty_bus import PtyBus
from dcoach.arm.dynamixel.servo import VirtualServo
from dcoach.arm.dynamixel.servo_chain import Faults, ServoChain

SUBSTEP = 0.02
"""Longest step [s] the shafts are moved in (a velocity-mode target is integrated in steps)."""


def step_shaft(servo: VirtualServo, dt: float, now: float) -> None:
    """Turn the shaft for `dt` [s] toward the servo's target, within its speed limit."""
    target = servo.target(dt)
    if target is None or dt <= 0:
        servo.sense(servo.raw, 0.0, now)
        return
    reach = servo.speed_limit() * dt
    move = float(np.clip(target - servo.raw, -reach, reach))
    servo.sense(servo.raw + move, move / dt, now)


class ServoBench:
    """Servos `ids` at `baud` [bit/s] on a pty (`port_path`); a context manager.

    No thread of its own moves the shafts: before each packet they are moved on by the time
    since the last one (exact, since only packets change where they go), so nothing competes
    with the bus for the processor."""

    def __init__(self, ids: list[int], baud: int = 57600, faults: Faults | None = None, seed: int = 0):
        self.faults = faults or Faults()
        self.chain = ServoChain(ids, self.faults, np.random.default_rng(seed), baud=baud)
        self.lock = threading.Lock()
        self.bus = PtyBus(self.chain, self.lock, before_packet=self.advance)
        self.port_path = self.bus.port_path
        self._start = self._last = time.monotonic()

    @property
    def hung_up(self) -> bool:
        return self.bus.hung_up

    def hang_up(self) -> None:
        self.bus.hang_up()

    def advance(self) -> None:
        """Move the shafts on to now (call with the lock held)."""
        now = time.monotonic()
        elapsed, self._last = now - self._last, now
        while elapsed > 0:
            dt = min(elapsed, SUBSTEP)
            elapsed -= dt
            for servo in self.chain.bus:
                step_shaft(servo, dt, now - elapsed - self._start)

    def start(self) -> "ServoBench":
        self.bus.start()
        return self

    def stop(self) -> None:
        self.bus.stop()

    def __enter__(self) -> "ServoBench":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()
