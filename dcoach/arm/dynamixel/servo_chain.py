"""A chain of emulated Dynamixel servos on one bus: which servos hear a packet, the status
packets they answer with (status return level, return delay) and the faults injected into them.
Pure: packets in, replies out, no port, no clock. The instructions themselves are in
instructions.py, each servo's table in servo.py."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dcoach.arm.dynamixel import control_table as table
from dcoach.arm.dynamixel.protocol import (ERROR_ALERT, ERROR_CRC, PING, READ, BULK_READ, FAST_BULK_READ,
                                           FAST_SYNC_READ, SYNC_READ, CorruptPacket, Packet, encode_fast_status,
                                           encode_status)
from dcoach.arm.dynamixel.instructions import HANDLERS, answer_unknown
from dcoach.arm.dynamixel.servo import VirtualServo

READS = {READ, SYNC_READ, BULK_READ, FAST_SYNC_READ, FAST_BULK_READ}
"""Instructions a servo still answers at Status Return Level 1."""


@dataclass
class Faults:
    """Faults the emulated bus injects, changeable while it runs."""

    drop_probability: float = 0.0
    """Chance that a servo's reply is not sent."""
    corrupt_probability: float = 0.0
    """Chance that a reply's CRC is wrong."""
    late_probability: float = 0.0
    """Chance that a reply comes `late_seconds` late (past the driver's timeout)."""
    late_seconds: float = 0.1
    hardware_errors: dict[int, int] = field(default_factory=dict)
    """Servo id -> Hardware Error Status bits raised on it (see protocol.HARDWARE_ERROR_BITS)."""


@dataclass
class Reply:
    """A status packet to send, after `delay` seconds."""

    data: bytes
    delay: float = 0.0


class ServoChain:
    """Servos on one bus, answering instruction packets as real ones do."""

    def __init__(self, ids: list[int], faults: Faults | None = None, rng: np.random.Generator | None = None,
                 baud: int = 57600):
        """ids: the servos' ids in bus order; baud: the Baud Rate they are set to [bit/s]."""
        self.bus = [VirtualServo(servo_id, baud=baud) for servo_id in ids]
        """The servos in bus order (their ids may change)."""
        self.faults = faults or Faults()
        self.rng = rng or np.random.default_rng(0)
        self.packets_handled = 0

    @property
    def servos(self) -> dict[int, VirtualServo]:
        """The servos by their present id, in bus order."""
        found: dict[int, VirtualServo] = {}
        for servo in self.bus:
            found.setdefault(servo.id, servo)
        return found

    # -- status packets -----------------------------------------------------------------------------
    def answers(self, servo: VirtualServo, instruction: int) -> bool:
        """Whether the servo's Status Return Level lets it answer `instruction`."""
        level = servo.status_return_level
        return instruction == PING or level >= 2 or (level == 1 and instruction in READS)

    def _error_byte(self, servo: VirtualServo, error: int) -> int:
        return error | (ERROR_ALERT if servo.hardware_error else 0)

    def _faulty(self, data: bytes, delay: float) -> Reply | None:
        faults = self.faults
        if self.rng.random() < faults.drop_probability:
            return None
        if self.rng.random() < faults.corrupt_probability:
            data = data[:-1] + bytes([data[-1] ^ 0x5A])
        if self.rng.random() < faults.late_probability:
            delay += faults.late_seconds
        return Reply(data, delay)

    def status(self, servo: VirtualServo, instruction: int, error: int = 0, params: bytes = b"",
               reply_id: int | None = None) -> Reply | None:
        """The servo's status packet for `instruction` (None: it stays silent), faults applied.
        reply_id: the id it answers under (default: its id now)."""
        if not self.answers(servo, instruction):
            return None
        data = encode_status(servo.id if reply_id is None else reply_id, self._error_byte(servo, error), params)
        return self._faulty(data, servo.return_delay)

    def fast_status(self, instruction: int, rows: list[tuple[VirtualServo, int, bytes]]) -> Reply | None:
        """The one status packet of a fast read: rows (servo, error, data) of the servos that answer."""
        rows = [(servo, error, data) for servo, error, data in rows if self.answers(servo, instruction)]
        if not rows:
            return None
        data = encode_fast_status([(servo.id, self._error_byte(servo, error), data) for servo, error, data in rows])
        return self._faulty(data, rows[0][0].return_delay)

    # -- packets ------------------------------------------------------------------------------------
    def _latch_faults(self) -> None:
        """A raised fault latches, and shuts the servo's torque off; a reboot clears it."""
        for servo in self.bus:
            bits = self.faults.hardware_errors.get(servo.id, 0)
            if bits:
                servo.memory[table.HARDWARE_ERROR_STATUS] |= bits
                servo.memory[table.TORQUE_ENABLE] = 0

    def handle(self, packet: Packet | CorruptPacket, line_baud: int | None = None) -> list[Reply]:
        """The replies to one packet, in bus order. line_baud: the speed the packet came at
        [bit/s] (None: unknown); a servo set to another speed hears only noise."""
        self.packets_handled += 1
        self._latch_faults()
        hearing = [servo for servo in self.bus if line_baud is None or servo.baud == line_baud]
        if isinstance(packet, CorruptPacket):
            replies = [self.status(servo, packet.instruction, ERROR_CRC)
                       for servo in hearing if servo.id == packet.id and packet.instruction is not None]
        elif packet.is_status:
            return []
        else:
            replies = HANDLERS.get(packet.instruction, answer_unknown)(self, packet, hearing)
        return [reply for reply in replies if reply is not None]
