"""What each Protocol 2.0 instruction does on a chain of emulated servos, and the status packets
it gets back (the e-manual's Protocol 2.0 page).

A handler takes the chain, the packet and the servos that hear it (at the line's baud rate) and
returns the replies in bus order (None for a status packet that is not sent). Broadcast (id 254):
a ping is answered by every servo; writes, reg writes, actions, reboots, resets and clears apply
to all without a reply; a plain read is not answered. Sync and bulk instructions are broadcast
by definition: each servo asked answers in the order asked, the fast ones in one shared packet.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from dcoach.arm.dynamixel import control_table as table
from dcoach.arm.dynamixel.protocol import (ACTION, BACKUP, BROADCAST_ID, BULK_READ, BULK_WRITE, CLEAR,
                                           ERROR_DATA_LENGTH, ERROR_DATA_RANGE, ERROR_INSTRUCTION, FACTORY_RESET,
                                           FAST_BULK_READ, FAST_SYNC_READ, PING, READ, REBOOT, REG_WRITE, SYNC_READ,
                                           SYNC_WRITE, WRITE, Packet)
from dcoach.arm.dynamixel.servo import BACKUP_KEY, CLEAR_MULTI_TURN, RESET_ALL, VirtualServo

if TYPE_CHECKING:
    from dcoach.arm.dynamixel.servo_chain import Reply, ServoChain

Replies = list["Reply | None"]
Handler = Callable[["ServoChain", Packet, list[VirtualServo]], Replies]


def _word(data: bytes, at: int) -> int:
    return int.from_bytes(data[at:at + 2], "little")


def _addressed(packet: Packet, hearing: list[VirtualServo]) -> list[VirtualServo]:
    """The servos a packet is for: all that hear a broadcast, else those of its id."""
    return hearing if packet.id == BROADCAST_ID else [servo for servo in hearing if servo.id == packet.id]


def _one_by_one(operation: Callable[[VirtualServo, bytes], int], length_ok: Callable[[bytes], bool]) -> Handler:
    """A handler for an instruction each addressed servo carries out on its own: it answers the
    error number of `operation` (a data length error when the parameters do not fit), under the
    id it has afterwards (a new ID answers at once), and nothing to a broadcast."""
    def handle(chain: "ServoChain", packet: Packet, hearing: list[VirtualServo]) -> Replies:
        replies: Replies = []
        for servo in _addressed(packet, hearing):
            error = operation(servo, packet.params) if length_ok(packet.params) else ERROR_DATA_LENGTH
            if packet.id != BROADCAST_ID:
                replies.append(chain.status(servo, packet.instruction, error))
        return replies
    return handle


def ping(chain: "ServoChain", packet: Packet, hearing: list[VirtualServo]) -> Replies:
    """Model number and firmware version; to a broadcast, every servo in the order of its id."""
    servos = sorted(_addressed(packet, hearing), key=lambda servo: servo.id)
    return [chain.status(servo, PING, 0, servo.read(table.MODEL_NUMBER, 2)[1]
                         + bytes([servo.memory[table.FIRMWARE_VERSION]])) for servo in servos]


def read(chain: "ServoChain", packet: Packet, hearing: list[VirtualServo]) -> Replies:
    if packet.id == BROADCAST_ID:
        return []  # a read has one answer: it cannot be broadcast
    replies: Replies = []
    for servo in _addressed(packet, hearing):
        if len(packet.params) != 4:
            replies.append(chain.status(servo, READ, ERROR_DATA_LENGTH))
            continue
        error, data = servo.read(_word(packet.params, 0), _word(packet.params, 2))
        replies.append(chain.status(servo, READ, error, data))
    return replies


def _write(servo: VirtualServo, params: bytes) -> int:
    return servo.write(_word(params, 0), params[2:])


def _reg_write(servo: VirtualServo, params: bytes) -> int:
    return servo.reg_write(_word(params, 0), params[2:])


def _factory_reset(servo: VirtualServo, params: bytes) -> int:
    return servo.factory_reset(params[0])


def _clear(servo: VirtualServo, params: bytes) -> int:
    return servo.clear_multi_turn() if params == CLEAR_MULTI_TURN else ERROR_DATA_RANGE


def _backup(servo: VirtualServo, params: bytes) -> int:
    return servo.backup(params[0]) if params[1:] == BACKUP_KEY else ERROR_DATA_RANGE


def factory_reset(chain: "ServoChain", packet: Packet, hearing: list[VirtualServo]) -> Replies:
    """As the others, but answered before the reset (under the old id, at the old baud rate),
    and a broadcast Reset All is ignored: it would give every servo id 1."""
    if packet.id == BROADCAST_ID and packet.params[:1] == bytes([RESET_ALL]):
        return []
    replies: Replies = []
    for servo in _addressed(packet, hearing):
        if len(packet.params) != 1:
            error = ERROR_DATA_LENGTH
        else:
            error = ERROR_DATA_RANGE if packet.params[0] not in (0x01, 0x02, RESET_ALL) else 0
        if packet.id != BROADCAST_ID:
            replies.append(chain.status(servo, FACTORY_RESET, error))
        if not error:
            _factory_reset(servo, packet.params)
    return replies


def reboot(chain: "ServoChain", packet: Packet, hearing: list[VirtualServo]) -> Replies:
    """Answered, then the servo restarts: RAM reset, torque off, the latched fault cleared."""
    replies: Replies = []
    for servo in _addressed(packet, hearing):
        if packet.params:
            replies.append(chain.status(servo, REBOOT, ERROR_DATA_LENGTH) if packet.id != BROADCAST_ID else None)
            continue
        if packet.id != BROADCAST_ID:
            replies.append(chain.status(servo, REBOOT))
        chain.faults.hardware_errors.pop(servo.id, None)
        servo.reboot()
    return replies


def _sync_rows(packet: Packet) -> tuple[int, int, list[int]] | None:
    """(address, length, ids) of a sync read, or None if malformed."""
    if packet.id != BROADCAST_ID or len(packet.params) < 5:
        return None
    return _word(packet.params, 0), _word(packet.params, 2), list(packet.params[4:])


def _bulk_rows(params: bytes, with_data: bool) -> list[tuple[int, int, int, bytes]] | None:
    """(id, address, length, data) of each servo of a bulk read or write, or None if malformed."""
    rows, at = [], 0
    while at < len(params):
        if at + 5 > len(params):
            return None
        servo_id, address, length = params[at], _word(params, at + 1), _word(params, at + 3)
        at += 5
        data = params[at:at + length] if with_data else b""
        if with_data:
            if length == 0 or at + length > len(params):
                return None
            at += length
        rows.append((servo_id, address, length, data))
    return rows or None


def _reads(packet: Packet, hearing: list[VirtualServo]) -> list[tuple[VirtualServo, int, bytes]]:
    """(servo, error, data) of a sync or bulk read, in the order asked, for the servos present."""
    if packet.instruction in (SYNC_READ, FAST_SYNC_READ):
        rows = _sync_rows(packet)
        asked = [] if rows is None else [(servo_id, rows[0], rows[1]) for servo_id in rows[2]]
    else:
        bulk = _bulk_rows(packet.params, with_data=False) if packet.id == BROADCAST_ID else None
        asked = [] if bulk is None else [(servo_id, address, length) for servo_id, address, length, _ in bulk]
    by_id = {servo.id: servo for servo in reversed(hearing)}
    found = []
    for servo_id, address, length in asked:
        servo = by_id.get(servo_id)
        if servo is not None:
            found.append((servo, *servo.read(address, length)))
    return found


def sync_or_bulk_read(chain: "ServoChain", packet: Packet, hearing: list[VirtualServo]) -> Replies:
    return [chain.status(servo, packet.instruction, error, data) for servo, error, data in _reads(packet, hearing)]


def fast_read(chain: "ServoChain", packet: Packet, hearing: list[VirtualServo]) -> Replies:
    return [chain.fast_status(packet.instruction, _reads(packet, hearing))]


def sync_write(chain: "ServoChain", packet: Packet, hearing: list[VirtualServo]) -> Replies:
    """Each servo named writes its slice; no status packets (a refused slice is dropped)."""
    if packet.id != BROADCAST_ID or len(packet.params) < 4:
        return []
    address, length = _word(packet.params, 0), _word(packet.params, 2)
    rows = packet.params[4:]
    if length == 0 or len(rows) % (length + 1):
        return []
    by_id = {servo.id: servo for servo in reversed(hearing)}
    targets = [(by_id.get(rows[at]), rows[at + 1:at + 1 + length]) for at in range(0, len(rows), length + 1)]
    for servo, data in targets:
        if servo is not None:
            servo.write(address, data)
    return []


def bulk_write(chain: "ServoChain", packet: Packet, hearing: list[VirtualServo]) -> Replies:
    """Each servo named writes its own address and data; no status packets."""
    rows = _bulk_rows(packet.params, with_data=True) if packet.id == BROADCAST_ID else None
    by_id = {servo.id: servo for servo in reversed(hearing)}
    targets = [(by_id.get(servo_id), address, data) for servo_id, address, _, data in rows or []]
    for servo, address, data in targets:
        if servo is not None:
            servo.write(address, data)
    return []


def answer_unknown(chain: "ServoChain", packet: Packet, hearing: list[VirtualServo]) -> Replies:
    """An instruction error from the servo addressed (a broadcast, or a sync or bulk instruction
    sent to one id, gets none)."""
    if packet.id == BROADCAST_ID:
        return []
    return [chain.status(servo, packet.instruction, ERROR_INSTRUCTION) for servo in _addressed(packet, hearing)]


def _sent_to_one(handler: Handler) -> Handler:
    """Sync and bulk instructions only exist as broadcasts: to one id they are an instruction error."""
    def handle(chain: "ServoChain", packet: Packet, hearing: list[VirtualServo]) -> Replies:
        return handler(chain, packet, hearing) if packet.id == BROADCAST_ID else answer_unknown(chain, packet, hearing)
    return handle


def _at_least(n: int) -> Callable[[bytes], bool]:
    return lambda params: len(params) >= n


def _exactly(n: int) -> Callable[[bytes], bool]:
    return lambda params: len(params) == n


HANDLERS: dict[int, Handler] = {
    PING: ping,
    READ: read,
    WRITE: _one_by_one(_write, _at_least(3)),
    REG_WRITE: _one_by_one(_reg_write, _at_least(3)),
    ACTION: _one_by_one(lambda servo, _: servo.action(), _exactly(0)),
    FACTORY_RESET: factory_reset,
    REBOOT: reboot,
    CLEAR: _one_by_one(_clear, _exactly(len(CLEAR_MULTI_TURN))),
    BACKUP: _one_by_one(_backup, _exactly(1 + len(BACKUP_KEY))),
    SYNC_READ: _sent_to_one(sync_or_bulk_read),
    BULK_READ: _sent_to_one(sync_or_bulk_read),
    FAST_SYNC_READ: _sent_to_one(fast_read),
    FAST_BULK_READ: _sent_to_one(fast_read),
    SYNC_WRITE: _sent_to_one(sync_write),
    BULK_WRITE: _sent_to_one(bulk_write),
}
"""Instruction code -> its handler."""
