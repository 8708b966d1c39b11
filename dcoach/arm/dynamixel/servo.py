"""One emulated XM430-W350: its control table with the e-manual's access rules and register
semantics, fed by a plant (the MuJoCo arm, or a free horn on a bench) with where its shaft is.

Pure: no port and no clock; the plant calls `sense` with the shaft's position and velocity and
the time, and asks `target` where to drive the shaft.
"""

from __future__ import annotations

import math

from dcoach.arm.dynamixel import control_table as table
from dcoach.arm.dynamixel.control_table import BY_NAME, COVERING, FIELDS, INDIRECT_BLOCKS, TABLE_END, Area, Field
from dcoach.arm.dynamixel.protocol import (MAX_PACKET_LENGTH, ERROR_ACCESS, ERROR_DATA_LENGTH, ERROR_DATA_LIMIT, ERROR_DATA_RANGE,
                                           ERROR_RESULT_FAIL)
from dcoach.errors import ConfigError

TICKS_PER_S_PER_UNIT = table.TICKS_PER_REVOLUTION * table.VELOCITY_UNIT_RPM / 60.0
"""Shaft speed [ticks/s] of one unit of the velocity registers (0.229 rpm)."""
RESET_ALL, RESET_ALL_BUT_ID, RESET_ALL_BUT_ID_AND_BAUD = 0xFF, 0x01, 0x02
"""Factory reset options."""
BACKUP_STORE, BACKUP_RESTORE = 0x01, 0x02
BACKUP_KEY = b"CTRL"
"""Control table backup: option byte, then these four bytes."""
CLEAR_MULTI_TURN = bytes([0x01, 0x44, 0x58, 0x4C, 0x22])
"""The Clear instruction's parameters that reset the multi-turn count (0x01, then "DXL\"")."""
MAX_READ = MAX_PACKET_LENGTH - 4
"""Most bytes one read may ask for (the status packet's LEN counts instruction, error and CRC too)."""
IN_POSITION_TICKS = 20
"""Moving Status reports 'in position' within this many ticks of the goal."""
AMBIENT_C, HOLDING_RISE_C, THERMAL_TIME_S = 25.0, 8.0, 300.0
"""Temperature model: ambient, the rise while torque holds the shaft, first-order time constant."""


def _encode(field: Field, value: int) -> bytes:
    return int(value).to_bytes(field.size, "little", signed=field.signed) if field.signed else \
        (int(value) & ((1 << 8 * field.size) - 1)).to_bytes(field.size, "little")


class VirtualServo:
    """One XM430-W350 on the bus: `read` / `write` / `reg_write` / `action` / `reboot` /
    `factory_reset` / `clear_multi_turn` / `backup` return the status error number (0: done)."""

    def __init__(self, servo_id: int, position: int = 2048, baud: int = 57600):
        """position: the shaft's raw ticks at power-up; baud: the Baud Rate the servo was set to [bit/s]."""
        self.memory = bytearray(TABLE_END)
        self._load_defaults(range(TABLE_END))
        self.memory[table.ID] = servo_id
        self.set(table.BAUD_RATE, baud_register(baud))
        self.backup_copy: bytes | None = None
        self.registered: list[tuple[int, int]] | None = None
        """A reg write's (address, byte) pairs waiting for its action."""
        self.raw = position
        """Shaft position [ticks], multi-turn, counted in the normal (CCW positive) direction."""
        self.raw_velocity = 0.0
        """Shaft velocity [ticks/s]."""
        self.turn_offset = 0
        """Whole turns [ticks] taken off by Clear Multi-Turn."""
        self.temperature = AMBIENT_C
        self.supply_voltage = 12.0
        """Input voltage [V] (the power supply's)."""
        self._velocity_target: float | None = None
        self._now = 0.0
        self.sense(position, 0.0, 0.0)
        self.set(table.GOAL_POSITION, self.get(table.PRESENT_POSITION))  # at power-up a servo's goal is where it is

    # -- the table as registers ---------------------------------------------------------------------
    def _load_defaults(self, addresses) -> None:
        wanted = set(addresses)
        for field in FIELDS:
            if field.address in wanted:
                self.memory[field.address:field.end] = _encode(field, field.default)

    def get(self, address: int) -> int:
        """The value of the item at `address`."""
        field = table.AT_ADDRESS[address]
        return int.from_bytes(self.memory[address:field.end], "little", signed=field.signed)

    def set(self, address: int, value: int) -> None:
        """Set an item, whatever its access (the servo's own doing, not a write)."""
        field = table.AT_ADDRESS[address]
        self.memory[address:field.end] = _encode(field, value)

    def u32(self, address: int) -> int:
        return int.from_bytes(self.memory[address:address + 4], "little", signed=True)

    def set_u32(self, address: int, value: int) -> None:
        self.memory[address:address + 4] = int(value).to_bytes(4, "little", signed=True)

    @property
    def id(self) -> int:
        return self.memory[table.ID]

    @property
    def torque(self) -> bool:
        return bool(self.memory[table.TORQUE_ENABLE])

    @property
    def goal(self) -> int:
        return self.get(table.GOAL_POSITION)

    @property
    def mode(self) -> int:
        return self.memory[table.OPERATING_MODE]

    @property
    def baud(self) -> int:
        """The line speed it listens at [bit/s]."""
        return table.BAUD_RATES[self.memory[table.BAUD_RATE]]

    @property
    def status_return_level(self) -> int:
        return self.memory[table.STATUS_RETURN_LEVEL]

    @property
    def return_delay(self) -> float:
        """Wait before a status packet [s]."""
        return 2e-6 * self.memory[table.RETURN_DELAY_TIME]

    @property
    def hardware_error(self) -> int:
        return self.memory[table.HARDWARE_ERROR_STATUS]

    @property
    def _sign(self) -> int:
        return -1 if self.memory[table.DRIVE_MODE] & 1 else 1  # Drive Mode bit 0: reverse mode

    # -- the plant's side ---------------------------------------------------------------------------
    def set_present(self, ticks: int) -> None:
        """The shaft is at `ticks` [raw], still (kept for callers that only know the position)."""
        self.sense(ticks, 0.0, self._now)

    def sense(self, raw: float, raw_velocity: float, now: float) -> None:
        """The shaft is at `raw` [ticks], turning at `raw_velocity` [ticks/s], at `now` [s]:
        update the Present registers, Moving, Moving Status, the tick and the temperature."""
        dt = max(0.0, now - self._now)
        self.raw, self.raw_velocity, self._now = raw, raw_velocity, now
        present = self._sign * round(raw) - self.turn_offset + self.get(table.HOMING_OFFSET)
        self.set(table.PRESENT_POSITION, present)
        units = self._sign * raw_velocity / TICKS_PER_S_PER_UNIT
        self.set(table.PRESENT_VELOCITY, round(units))
        moving = abs(units) > self.get(table.MOVING_THRESHOLD)
        self.memory[table.MOVING] = int(moving)
        in_position = abs(self.goal - present) <= IN_POSITION_TICKS and self.mode in (3, 4, 5)
        profile = 0 if self.get(table.PROFILE_VELOCITY) == 0 else (3 if self.get(table.PROFILE_ACCELERATION) else 1)  # step / trapezoid / rectangle
        self.memory[table.MOVING_STATUS] = int(in_position) | (int(moving) << 1) | (profile << 4)
        self.set(table.REALTIME_TICK, int(now * 1000) % 32768)
        self.set(table.PRESENT_INPUT_VOLTAGE, round(10 * self.supply_voltage))
        settle = AMBIENT_C + (HOLDING_RISE_C if self.torque else 0.0)
        self.temperature += (settle - self.temperature) * (1 - math.exp(-dt / THERMAL_TIME_S))
        self.memory[table.PRESENT_TEMPERATURE] = round(self.temperature)

    def _to_raw(self, position: float) -> float:
        return self._sign * (position - self.get(table.HOMING_OFFSET) + self.turn_offset)

    def target(self, dt: float) -> float | None:
        """Where the shaft is driven [raw ticks] for the next `dt` [s]; None: torque off (free)."""
        if not self.torque or self.hardware_error:
            self._velocity_target = None
            return None
        if self.mode == table.VELOCITY_CONTROL:
            if self._velocity_target is None:
                self._velocity_target = float(self.raw)
            # Integrated ahead of the shaft but never far: a stalled shaft does not wind the target up.
            speed = self._sign * self.get(table.GOAL_VELOCITY) * TICKS_PER_S_PER_UNIT
            self._velocity_target = min(max(self._velocity_target + speed * dt, self.raw - 200), self.raw + 200)
            return self._velocity_target
        self._velocity_target = None
        if self.mode in (table.CURRENT_CONTROL, table.PWM_CONTROL):
            return float(self.raw)  # no torque model: the shaft stays where it is
        return self._to_raw(self.goal)

    def speed_limit(self) -> float:
        """The fastest the servo turns its shaft now [ticks/s] (Profile Velocity, else Velocity Limit)."""
        limit = self.get(table.VELOCITY_LIMIT)
        profile = self.get(table.PROFILE_VELOCITY)
        return TICKS_PER_S_PER_UNIT * (min(profile, limit) if profile and self.mode != table.VELOCITY_CONTROL else limit)

    # -- reading and writing ------------------------------------------------------------------------
    def _resolve(self, address: int) -> int:
        """The address a byte stands for: an Indirect Data byte stands for its Indirect Address's."""
        for first_address, first_data, items in INDIRECT_BLOCKS:
            if first_data <= address < first_data + items:
                item = address - first_data
                return int.from_bytes(self.memory[first_address + 2 * item:first_address + 2 * item + 2], "little")
        return address

    def read(self, address: int, length: int) -> tuple[int, bytes]:
        """(error, data) of a read: reserved bytes read 0; a read that leaves the table is refused
        with an access error, still carrying `length` bytes of 0 (readers index the data whatever
        the error byte says)."""
        if length > MAX_READ:
            return ERROR_DATA_LENGTH, b""  # its status packet would be longer than a packet may be
        if address < 0 or length < 1 or address + length > TABLE_END:
            return ERROR_ACCESS, bytes(max(length, 0))
        targets = (self._resolve(a) for a in range(address, address + length))
        return 0, bytes(self.memory[t] if t < TABLE_END else 0 for t in targets)

    def _check(self, address: int, data: bytes) -> tuple[int, list[tuple[int, int]]]:
        """Whether a write may happen: (error, the (address, byte) pairs it writes)."""
        if not data:
            return ERROR_DATA_LENGTH, []
        if address < 0 or address + len(data) > TABLE_END:
            return ERROR_ACCESS, []
        pairs = [(self._resolve(address + i), byte) for i, byte in enumerate(data)]
        by_field: dict[str, dict[int, int]] = {}
        for target, byte in pairs:
            field = COVERING[target] if target < TABLE_END else None
            if field is None:
                return ERROR_ACCESS, []  # a reserved address
            by_field.setdefault(field.name, {})[target] = byte
        values: dict[str, int] = {}
        for name, written in by_field.items():
            field = BY_NAME[name]
            if len(written) != field.size:
                return ERROR_DATA_LENGTH, []  # part of an item
            if not field.writable or (field.area is Area.EEPROM and self.torque):
                return ERROR_ACCESS, []
            raw = bytes(written[a] for a in range(field.address, field.end))
            values[name] = int.from_bytes(raw, "little", signed=field.signed)
        for name, value in values.items():
            error = self._value_error(BY_NAME[name], value, values)
            if error:
                return error, []
        return 0, pairs

    def _value_error(self, field: Field, value: int, values: dict[str, int]) -> int:
        if field.low is not None and not field.low <= value <= field.high:
            return ERROR_DATA_RANGE
        if field.name == "Operating Mode" and value not in table.OPERATING_MODES:
            return ERROR_DATA_RANGE
        if field.name == "Baud Rate" and value not in table.BAUD_RATES:
            return ERROR_DATA_RANGE
        if self.hardware_error and field.name in ("Goal Position", "Goal Velocity", "Torque Enable") and value:
            return ERROR_ACCESS  # a latched hardware error shuts the servo down until a reboot
        if field.limit == "Position Limits":
            if self.mode == table.POSITION_CONTROL and not (
                    self.get(table.MIN_POSITION_LIMIT) <= value <= self.get(table.MAX_POSITION_LIMIT)):
                return ERROR_DATA_LIMIT
        elif field.limit is not None and abs(value) > values.get(field.limit, self.get(BY_NAME[field.limit].address)):
            return ERROR_DATA_LIMIT
        return 0

    def _apply(self, pairs: list[tuple[int, int]]) -> None:
        was_on = self.torque
        for target, byte in pairs:
            self.memory[target] = byte
        if self.torque and not was_on:
            self._velocity_target = None
        self.sense(self.raw, self.raw_velocity, self._now)  # a new homing offset or drive mode shows at once

    def write(self, address: int, data: bytes) -> int:
        """A Write: all of it or nothing."""
        error, pairs = self._check(address, data)
        if not error:
            self._apply(pairs)
        return error

    def reg_write(self, address: int, data: bytes) -> int:
        """A Reg Write: checked now, applied at the next Action."""
        error, pairs = self._check(address, data)
        if not error:
            self.registered = pairs
            self.memory[table.REGISTERED_INSTRUCTION] = 1
        return error

    def action(self) -> int:
        """Apply the registered write; a result failure if there is none."""
        if self.registered is None:
            return ERROR_RESULT_FAIL
        pairs, self.registered = self.registered, None
        self.memory[table.REGISTERED_INSTRUCTION] = 0
        self._apply(pairs)
        return 0

    # -- whole-servo instructions ------------------------------------------------------------------
    def reboot(self) -> None:
        """As at power-up: RAM to its initial values (torque off, faults cleared), EEPROM kept."""
        self._load_defaults(range(table.EEPROM_END, TABLE_END))  # indirect addresses are RAM too
        self.registered = None
        self._velocity_target = None
        self.sense(self.raw, self.raw_velocity, self._now)
        self.set(table.GOAL_POSITION, self.get(table.PRESENT_POSITION))

    def factory_reset(self, option: int) -> int:
        """Every item to its factory value, except the ID (option 0x01), or the ID and baud rate (0x02)."""
        if option not in (RESET_ALL, RESET_ALL_BUT_ID, RESET_ALL_BUT_ID_AND_BAUD):
            return ERROR_DATA_RANGE
        kept = {table.ID: self.memory[table.ID], table.BAUD_RATE: self.memory[table.BAUD_RATE]}
        self._load_defaults(range(TABLE_END))
        if option in (RESET_ALL_BUT_ID, RESET_ALL_BUT_ID_AND_BAUD):
            self.memory[table.ID] = kept[table.ID]
        if option == RESET_ALL_BUT_ID_AND_BAUD:
            self.memory[table.BAUD_RATE] = kept[table.BAUD_RATE]
        self.turn_offset = 0
        self.reboot()
        return 0

    def clear_multi_turn(self) -> int:
        """Present Position back within one turn (0..4095 before the homing offset), the goal
        moved by the same whole turns; a result failure while the shaft moves."""
        if self.memory[table.MOVING]:
            return ERROR_RESULT_FAIL
        position = self._sign * round(self.raw) - self.turn_offset
        turns = (position // table.TICKS_PER_REVOLUTION) * table.TICKS_PER_REVOLUTION
        self.turn_offset += turns
        self.set(table.GOAL_POSITION, max(-1048575, min(1048575, self.goal - turns)))
        self.sense(self.raw, self.raw_velocity, self._now)
        return 0

    def backup(self, option: int) -> int:
        """Control table backup: store (0x01) or restore (0x02) the whole table; torque must be off."""
        if self.torque:
            return ERROR_ACCESS
        if option == BACKUP_STORE:
            self.backup_copy = bytes(self.memory)
            self.memory[table.BACKUP_READY] = 1
            return 0
        if option == BACKUP_RESTORE:
            if self.backup_copy is None:
                return ERROR_RESULT_FAIL
            self.memory[:] = self.backup_copy
            self.sense(self.raw, self.raw_velocity, self._now)
            return 0
        return ERROR_DATA_RANGE


def baud_register(baud: int) -> int:
    """The Baud Rate register value for `baud` [bit/s]."""
    for value, rate in table.BAUD_RATES.items():
        if rate == baud:
            return value
    raise ConfigError(f"an XM430 cannot run at {baud} baud; it can at {sorted(table.BAUD_RATES.values())}")
