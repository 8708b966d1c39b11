"""Dynamixel Protocol 2.0 packets: CRC, byte stuffing, instruction and status packets, and a
stream decoder that finds packets in bytes from a serial line (and never raises on bad input).

    FF FF FD 00 | ID | LEN_L LEN_H | INSTRUCTION | PARAMETERS... | CRC_L CRC_H
    (LEN counts instruction, parameters and CRC; a status packet's first parameter is its error byte)
"""

from __future__ import annotations

from dataclasses import dataclass

HEADER = b"\xff\xff\xfd\x00"
BROADCAST_ID = 0xFE

PING, READ, WRITE, REG_WRITE, ACTION, FACTORY_RESET, REBOOT, CLEAR = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x08, 0x10
BACKUP, STATUS = 0x20, 0x55
SYNC_READ, SYNC_WRITE, FAST_SYNC_READ, BULK_READ, BULK_WRITE, FAST_BULK_READ = 0x82, 0x83, 0x8A, 0x92, 0x93, 0x9A
INSTRUCTIONS = {PING: "ping", READ: "read", WRITE: "write", REG_WRITE: "reg write", ACTION: "action",
                FACTORY_RESET: "factory reset", REBOOT: "reboot", CLEAR: "clear", BACKUP: "control table backup",
                STATUS: "status", SYNC_READ: "sync read", SYNC_WRITE: "sync write", FAST_SYNC_READ: "fast sync read",
                BULK_READ: "bulk read", BULK_WRITE: "bulk write", FAST_BULK_READ: "fast bulk read"}
"""Protocol 2.0 instructions (the codes of dynamixel-sdk's robotis_def.py)."""

# The status packet's error byte: bit 7 says a hardware error is latched (see HARDWARE_ERROR_BITS);
# the low 7 bits carry the processing error number.
ERROR_ALERT = 0x80
ERROR_RESULT_FAIL, ERROR_INSTRUCTION, ERROR_CRC, ERROR_DATA_RANGE, ERROR_DATA_LENGTH, ERROR_DATA_LIMIT, \
    ERROR_ACCESS = 1, 2, 3, 4, 5, 6, 7

HARDWARE_ERROR_BITS = {0: "input voltage error", 2: "overheating", 3: "motor encoder error",
                       4: "electrical shock", 5: "overload"}
"""Bits of the Hardware Error Status register (X series, address 70) and what they mean."""

MAX_PACKET_LENGTH = 1024
"""Longest LEN accepted: longer ones are taken as noise."""


def _crc_table() -> list[int]:
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) if crc & 0x8000 else (crc << 1)
        table.append(crc & 0xFFFF)
    return table


_CRC_TABLE = _crc_table()


def crc16(data: bytes) -> int:
    """The protocol's CRC-16 (polynomial 0x8005, initial 0, not reflected) of `data`."""
    crc = 0
    for byte in data:
        crc = ((crc << 8) ^ _CRC_TABLE[((crc >> 8) ^ byte) & 0xFF]) & 0xFFFF
    return crc


def stuff(payload: bytes) -> bytes:
    """Byte stuffing: FF FF FD inside the instruction and parameters becomes FF FF FD FD."""
    return payload.replace(b"\xff\xff\xfd", b"\xff\xff\xfd\xfd")


def unstuff(payload: bytes) -> bytes:
    return payload.replace(b"\xff\xff\xfd\xfd", b"\xff\xff\xfd")


@dataclass(frozen=True)
class Packet:
    """A decoded packet: `params` unstuffed; for a status packet, `error` is its error byte."""

    id: int
    instruction: int
    params: bytes = b""
    error: int | None = None

    @property
    def is_status(self) -> bool:
        return self.instruction == STATUS


def encode(id: int, instruction: int, params: bytes = b"", error: int | None = None) -> bytes:
    """The bytes of a packet (a status packet when error is given)."""
    body = bytes([instruction]) + (bytes([error]) if error is not None else b"") + bytes(params)
    body = stuff(body)
    length = len(body) + 2
    packet = HEADER + bytes([id, length & 0xFF, length >> 8]) + body
    crc = crc16(packet)
    return packet + bytes([crc & 0xFF, crc >> 8])


def encode_status(id: int, error: int = 0, params: bytes = b"") -> bytes:
    return encode(id, STATUS, params, error=error)


def encode_fast_status(rows: list[tuple[int, int, bytes]]) -> bytes:
    """The one status packet (id 0xFE) of a fast sync or bulk read: for each servo, in order,
    its error byte, id, data and a CRC of the packet so far (each servo appends its part on the
    bus); the last servo's CRC is the packet's. Not byte-stuffed: readers of fast replies (the
    SDK's) do not unstuff them. rows: (id, error, data)."""
    length = 1 + sum(len(data) + 4 for _, _, data in rows)
    packet = bytearray(HEADER + bytes([BROADCAST_ID, length & 0xFF, length >> 8, STATUS]))
    for servo_id, error, data in rows:
        packet += bytes([error, servo_id]) + data
        crc = crc16(bytes(packet))
        packet += bytes([crc & 0xFF, crc >> 8])
    return bytes(packet)


def u16(value: int) -> bytes:
    return int(value & 0xFFFF).to_bytes(2, "little")


def u32(value: int) -> bytes:
    return int(value & 0xFFFFFFFF).to_bytes(4, "little")


def s32(data: bytes) -> int:
    """A little-endian signed 32-bit value (positions may be negative in extended modes)."""
    return int.from_bytes(data[:4], "little", signed=True)


class CorruptPacket(Exception):
    """A packet with a valid header and length whose CRC does not match (returned, not raised);
    `id` and `instruction` are as received (a servo answers a CRC error to its own id)."""

    def __init__(self, message: str, id: int | None = None, instruction: int | None = None):
        super().__init__(message)
        self.id = id
        self.instruction = instruction


class StreamDecoder:
    """Finds packets in a byte stream, across reads that split them.

    `feed(data)` returns what completed: Packet objects, and CorruptPacket for packets whose CRC
    failed. Bytes before a header, impossible lengths and truncated garbage are skipped. No
    input makes it raise.
    """

    def __init__(self) -> None:
        self.buffer = bytearray()
        self.skipped = 0
        """Bytes thrown away as noise so far."""

    def feed(self, data: bytes) -> list[Packet | CorruptPacket]:
        self.buffer += data
        found: list[Packet | CorruptPacket] = []
        while True:
            start = self.buffer.find(HEADER)
            if start < 0:
                keep = 3  # a header may be split across reads
                self.skipped += max(0, len(self.buffer) - keep)
                del self.buffer[:max(0, len(self.buffer) - keep)]
                return found
            if start:
                self.skipped += start
                del self.buffer[:start]
            if len(self.buffer) < 7:
                return found
            length = self.buffer[5] | (self.buffer[6] << 8)
            if length < 3 or length > MAX_PACKET_LENGTH:
                self.skipped += 1
                del self.buffer[:1]
                continue
            total = 7 + length
            if len(self.buffer) < total:
                return found
            raw = bytes(self.buffer[:total])
            crc = raw[-2] | (raw[-1] << 8)
            if crc16(raw[:-2]) != crc:
                found.append(CorruptPacket(f"CRC mismatch in {raw.hex(' ')}", raw[4], raw[7]))
                del self.buffer[:total]
                continue
            del self.buffer[:total]
            body = unstuff(raw[7:-2])
            instruction = body[0]
            if instruction == STATUS:
                if len(body) < 2:
                    found.append(CorruptPacket(f"status packet without an error byte: {raw.hex(' ')}"))
                    continue
                found.append(Packet(raw[4], instruction, bytes(body[2:]), error=body[1]))
            else:
                found.append(Packet(raw[4], instruction, bytes(body[1:])))
