"""A chain of emulated Dynamixel servos on one bus: control tables, and the status packets they
answer instruction packets with, faults included. Pure: bytes in, bytes out, no port, no clock."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dcoach.arm.dynamixel import control_table as table
from dcoach.arm.dynamixel.protocol import (BROADCAST_ID, ERROR_ACCESS, ERROR_ALERT, ERROR_DATA_LENGTH,
                                           ERROR_INSTRUCTION, PING, READ, REBOOT, SYNC_READ, SYNC_WRITE, WRITE,
                                           Packet, encode_status, u16)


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


class VirtualServo:
    """One servo's control table."""

    def __init__(self, servo_id: int, model: int = table.XM430_W350, position: int = 2048):
        self.memory = bytearray(table.TABLE_SIZE)
        self.memory[table.MODEL_NUMBER:table.MODEL_NUMBER + 2] = u16(model)
        self.memory[table.FIRMWARE_VERSION] = 48
        self.memory[table.ID] = servo_id
        self.set_present(position)
        self.set_u32(table.GOAL_POSITION, position)

    @property
    def id(self) -> int:
        return self.memory[table.ID]

    def u32(self, address: int) -> int:
        return int.from_bytes(self.memory[address:address + 4], "little", signed=True)

    def set_u32(self, address: int, value: int) -> None:
        self.memory[address:address + 4] = int(value).to_bytes(4, "little", signed=True)

    def set_present(self, ticks: int) -> None:
        self.set_u32(table.PRESENT_POSITION, ticks)

    @property
    def torque(self) -> bool:
        return bool(self.memory[table.TORQUE_ENABLE])

    @property
    def goal(self) -> int:
        return self.u32(table.GOAL_POSITION)

    def read(self, address: int, length: int) -> bytes | None:
        if address < 0 or length < 1 or address + length > len(self.memory):
            return None
        return bytes(self.memory[address:address + length])

    def write(self, address: int, data: bytes) -> int:
        """Write to the table; returns the status error number (0 if written)."""
        if address < 0 or address + len(data) > len(self.memory) or not data:
            return ERROR_ACCESS
        if address == table.GOAL_POSITION and self.memory[table.HARDWARE_ERROR_STATUS]:
            return ERROR_ACCESS  # a latched hardware error shuts the servo down
        self.memory[address:address + len(data)] = data
        if self.memory[table.HARDWARE_ERROR_STATUS]:
            self.memory[table.TORQUE_ENABLE] = 0
        return 0


class ServoChain:
    """Servos on one bus, answering instruction packets as real ones do."""

    def __init__(self, ids: list[int], faults: Faults | None = None, rng: np.random.Generator | None = None):
        self.servos = {servo_id: VirtualServo(servo_id) for servo_id in ids}
        self.faults = faults or Faults()
        self.rng = rng or np.random.default_rng(0)
        self.packets_handled = 0

    def _status(self, servo: VirtualServo, error: int = 0, params: bytes = b"") -> Reply | None:
        faults = self.faults
        if servo.memory[table.HARDWARE_ERROR_STATUS]:
            error |= ERROR_ALERT
        if self.rng.random() < faults.drop_probability:
            return None
        data = encode_status(servo.id, error, params)
        if self.rng.random() < faults.corrupt_probability:
            data = data[:-1] + bytes([data[-1] ^ 0x5A])
        delay = faults.late_seconds if self.rng.random() < faults.late_probability else 0.0
        return Reply(data, delay)

    def handle(self, packet: Packet) -> list[Reply]:
        """The replies to one instruction packet, in bus order."""
        self.packets_handled += 1
        for servo in self.servos.values():  # a raised fault latches, and shuts the servo's torque off
            bits = self.faults.hardware_errors.get(servo.id, 0)
            servo.memory[table.HARDWARE_ERROR_STATUS] = bits
            if bits:
                servo.memory[table.TORQUE_ENABLE] = 0
        if packet.is_status:
            return []
        params = packet.params
        targets = list(self.servos.values()) if packet.id == BROADCAST_ID else (
            [self.servos[packet.id]] if packet.id in self.servos else [])
        replies: list[Reply | None] = []
        if packet.instruction == PING:
            for servo in targets:
                replies.append(self._status(servo, 0, servo.read(table.MODEL_NUMBER, 2) + bytes(
                    [servo.memory[table.FIRMWARE_VERSION]])))
        elif packet.instruction == READ and packet.id != BROADCAST_ID:
            for servo in targets:
                if len(params) != 4:
                    replies.append(self._status(servo, ERROR_DATA_LENGTH))
                    continue
                data = servo.read(int.from_bytes(params[:2], "little"), int.from_bytes(params[2:4], "little"))
                replies.append(self._status(servo, ERROR_ACCESS) if data is None else self._status(servo, 0, data))
        elif packet.instruction == WRITE and packet.id != BROADCAST_ID:
            for servo in targets:
                if len(params) < 3:
                    replies.append(self._status(servo, ERROR_DATA_LENGTH))
                    continue
                replies.append(self._status(servo, servo.write(int.from_bytes(params[:2], "little"), params[2:])))
        elif packet.instruction == SYNC_READ and packet.id == BROADCAST_ID and len(params) >= 5:
            address, length = int.from_bytes(params[:2], "little"), int.from_bytes(params[2:4], "little")
            for servo_id in params[4:]:  # each answers in the order asked
                servo = self.servos.get(servo_id)
                if servo is not None:
                    data = servo.read(address, length)
                    replies.append(self._status(servo, ERROR_ACCESS) if data is None else self._status(servo, 0, data))
        elif packet.instruction == SYNC_WRITE and packet.id == BROADCAST_ID and len(params) >= 4:
            address, length = int.from_bytes(params[:2], "little"), int.from_bytes(params[2:4], "little")
            rows = params[4:]
            if length > 0 and len(rows) % (length + 1) == 0:
                for start in range(0, len(rows), length + 1):
                    servo = self.servos.get(rows[start])
                    if servo is not None:
                        servo.write(address, rows[start + 1:start + 1 + length])
            # no status packets for a sync write
        elif packet.instruction == REBOOT and packet.id != BROADCAST_ID:
            for servo in targets:
                self.faults.hardware_errors.pop(servo.id, None)
                servo.memory[table.HARDWARE_ERROR_STATUS] = 0
                replies.append(self._status(servo))
        else:
            for servo in targets if packet.id != BROADCAST_ID else []:
                replies.append(self._status(servo, ERROR_INSTRUCTION))
        return [reply for reply in replies if reply is not None]
