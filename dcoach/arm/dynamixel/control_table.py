"""The XM430-W350's control table (ROBOTIS e-manual, model number 1020, firmware 45+) as data:
each item's address, size, access, area, factory value and allowed range.

The driver uses the address constants; the emulated servo (servo.py) takes everything else from
`FIELDS`. Addresses between items are reserved: they read as 0 and refuse writes.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum


class Area(Enum):
    EEPROM = "EEPROM"
    """Kept over power cycles (and reboots); locked while torque is on."""
    RAM = "RAM"
    """Reset to the factory value at power-up and reboot."""


@dataclass(frozen=True)
class Field:
    """One item of the control table."""

    name: str
    address: int
    size: int
    """Bytes (1, 2 or 4), little-endian."""
    writable: bool
    area: Area
    default: int = 0
    """Factory (initial) value."""
    low: int | None = None
    """Smallest value a write may give (None: any value of the size)."""
    high: int | None = None
    signed: bool = False
    limit: str | None = None
    """For goals: the name of the register whose value bounds this one (a Data Limit Error past it)."""

    @property
    def end(self) -> int:
        return self.address + self.size


def _rw(name, address, size, default=0, low=None, high=None, signed=False, area=Area.RAM, limit=None) -> Field:
    return Field(name, address, size, True, area, default, low, high, signed, limit)


def _ro(name, address, size, default=0, signed=False, area=Area.RAM) -> Field:
    return Field(name, address, size, False, area, default, signed=signed)


E = Area.EEPROM
MODEL_NUMBER_XM430_W350 = 1020
XM430_W350 = MODEL_NUMBER_XM430_W350
"""Model number the emulator answers pings with."""
FIRMWARE = 48

INDIRECT_BLOCKS = ((168, 224, 28), (578, 634, 28))
"""(first Indirect Address, first Indirect Data, items): Indirect Address n (2 bytes) says which
address Indirect Data n (1 byte) stands for."""

FIELDS: tuple[Field, ...] = (
    _ro("Model Number", 0, 2, MODEL_NUMBER_XM430_W350, area=E),
    _ro("Model Information", 2, 4, area=E),
    _ro("Firmware Version", 6, 1, FIRMWARE, area=E),
    _rw("ID", 7, 1, 1, 0, 252, area=E),
    _rw("Baud Rate", 8, 1, 1, 0, 7, area=E),
    _rw("Return Delay Time", 9, 1, 250, 0, 254, area=E),
    _rw("Drive Mode", 10, 1, 0, 0, 13, area=E),
    _rw("Operating Mode", 11, 1, 3, 0, 16, area=E),
    _rw("Secondary ID", 12, 1, 255, 0, 255, area=E),
    _rw("Protocol Type", 13, 1, 2, 1, 2, area=E),
    _rw("Homing Offset", 20, 4, 0, -1044479, 1044479, signed=True, area=E),
    _rw("Moving Threshold", 24, 4, 10, 0, 1023, area=E),
    _rw("Temperature Limit", 31, 1, 80, 0, 100, area=E),
    _rw("Max Voltage Limit", 32, 2, 160, 60, 160, area=E),
    _rw("Min Voltage Limit", 34, 2, 95, 60, 160, area=E),
    _rw("PWM Limit", 36, 2, 885, 0, 885, area=E),
    _rw("Current Limit", 38, 2, 1193, 0, 1193, area=E),
    _rw("Velocity Limit", 44, 4, 200, 0, 1023, area=E),
    _rw("Max Position Limit", 48, 4, 4095, 0, 4095, area=E),
    _rw("Min Position Limit", 52, 4, 0, 0, 4095, area=E),
    _rw("Startup Configuration", 60, 1, 0, 0, 3, area=E),
    _rw("Shutdown", 63, 1, 52, 0, 255, area=E),
    _rw("Torque Enable", 64, 1, 0, 0, 1),
    _rw("LED", 65, 1, 0, 0, 1),
    _rw("Status Return Level", 68, 1, 2, 0, 2),
    _ro("Registered Instruction", 69, 1),
    _ro("Hardware Error Status", 70, 1),
    _rw("Velocity I Gain", 76, 2, 1920, 0, 16383),
    _rw("Velocity P Gain", 78, 2, 100, 0, 16383),
    _rw("Position D Gain", 80, 2, 0, 0, 16383),
    _rw("Position I Gain", 82, 2, 0, 0, 16383),
    _rw("Position P Gain", 84, 2, 800, 0, 16383),
    _rw("Feedforward 2nd Gain", 88, 2, 0, 0, 16383),
    _rw("Feedforward 1st Gain", 90, 2, 0, 0, 16383),
    _rw("Bus Watchdog", 98, 1, 0, 0, 127),
    _rw("Goal PWM", 100, 2, 885, -885, 885, signed=True, limit="PWM Limit"),
    _rw("Goal Current", 102, 2, 1193, -1193, 1193, signed=True, limit="Current Limit"),
    _rw("Goal Velocity", 104, 4, 0, -1023, 1023, signed=True, limit="Velocity Limit"),
    _rw("Profile Acceleration", 108, 4, 0, 0, 32767),
    _rw("Profile Velocity", 112, 4, 0, 0, 32767),
    _rw("Goal Position", 116, 4, 0, -1048575, 1048575, signed=True, limit="Position Limits"),
    _ro("Realtime Tick", 120, 2),
    _ro("Moving", 122, 1),
    _ro("Moving Status", 123, 1),
    _ro("Present PWM", 124, 2, signed=True),
    _ro("Present Current", 126, 2, signed=True),
    _ro("Present Velocity", 128, 4, signed=True),
    _ro("Present Position", 132, 4, signed=True),
    _ro("Velocity Trajectory", 136, 4, signed=True),
    _ro("Position Trajectory", 140, 4, signed=True),
    _ro("Present Input Voltage", 144, 2, 120),
    _ro("Present Temperature", 146, 1, 30),
    _ro("Backup Ready", 147, 1),
    *(_rw(f"Indirect Address {first_item + n}", first_address + 2 * n, 2, first_data + n, 64, 661)
      for first_item, (first_address, first_data, items) in ((1, INDIRECT_BLOCKS[0]), (29, INDIRECT_BLOCKS[1]))
      for n in range(items)),
    *(_rw(f"Indirect Data {first_item + n}", first_data + n, 1, 0, 0, 255)
      for first_item, (_, first_data, items) in ((1, INDIRECT_BLOCKS[0]), (29, INDIRECT_BLOCKS[1]))
      for n in range(items)),
)
"""Every item, by address within each area."""

TABLE_END = max(field.end for field in FIELDS)
"""One past the last address (662): reads and writes past it are refused."""
EEPROM_END = 64
"""Addresses below this are EEPROM."""

BY_NAME = {field.name: field for field in FIELDS}
AT_ADDRESS: dict[int, Field] = {field.address: field for field in FIELDS}
"""The item that starts at each address."""
COVERING: list[Field | None] = [None] * TABLE_END
"""The item each byte belongs to (None: reserved)."""
for _field in FIELDS:
    for _byte in range(_field.address, _field.end):
        COVERING[_byte] = _field

BAUD_RATES = {0: 9600, 1: 57600, 2: 115200, 3: 1_000_000, 4: 2_000_000, 5: 3_000_000, 6: 4_000_000, 7: 4_500_000}
"""Baud Rate register value -> bits per second."""
POSITION_CONTROL, EXTENDED_POSITION_CONTROL, VELOCITY_CONTROL = 3, 4, 1
CURRENT_CONTROL, CURRENT_BASED_POSITION_CONTROL, PWM_CONTROL = 0, 5, 16
OPERATING_MODES = {CURRENT_CONTROL: "current", VELOCITY_CONTROL: "velocity", POSITION_CONTROL: "position",
                   EXTENDED_POSITION_CONTROL: "extended position", CURRENT_BASED_POSITION_CONTROL: "current-based position",
                   PWM_CONTROL: "PWM"}
"""Operating Mode register values the XM430 accepts."""

# Addresses the rest of the project uses.
MODEL_NUMBER = 0          # 2 bytes
FIRMWARE_VERSION = 6      # 1 byte
ID = 7                    # 1 byte
BAUD_RATE = 8             # 1 byte: see BAUD_RATES
RETURN_DELAY_TIME = 9     # 1 byte [2 us]
DRIVE_MODE = 10           # 1 byte: bit 0 reverses the direction
OPERATING_MODE = 11       # 1 byte: see OPERATING_MODES
HOMING_OFFSET = 20        # 4 bytes [ticks], added to the present position
MOVING_THRESHOLD = 24     # 4 bytes [0.229 rpm]
VELOCITY_LIMIT = 44       # 4 bytes [0.229 rpm]
MAX_POSITION_LIMIT = 48   # 4 bytes [ticks]
MIN_POSITION_LIMIT = 52   # 4 bytes [ticks]
TORQUE_ENABLE = 64        # 1 byte: 1 on, 0 off
LED = 65                  # 1 byte
STATUS_RETURN_LEVEL = 68  # 1 byte: 0 ping only, 1 ping and reads, 2 all
REGISTERED_INSTRUCTION = 69  # 1 byte: 1 while a reg write waits for its action
HARDWARE_ERROR_STATUS = 70  # 1 byte: see protocol.HARDWARE_ERROR_BITS
GOAL_VELOCITY = 104       # 4 bytes [0.229 rpm]
PROFILE_ACCELERATION = 108  # 4 bytes [214.577 rev/min^2]
PROFILE_VELOCITY = 112    # 4 bytes [0.229 rpm], 0: as fast as the velocity limit lets it
GOAL_POSITION = 116       # 4 bytes [ticks]
REALTIME_TICK = 120       # 2 bytes [ms], wraps at 32768
MOVING = 122              # 1 byte
MOVING_STATUS = 123       # 1 byte
PRESENT_VELOCITY = 128    # 4 bytes [0.229 rpm]
PRESENT_POSITION = 132    # 4 bytes [ticks]
PRESENT_INPUT_VOLTAGE = 144  # 2 bytes [0.1 V]
PRESENT_TEMPERATURE = 146    # 1 byte [deg C]
BACKUP_READY = 147        # 1 byte: 1 once a control table backup is stored
TICKS_PER_REVOLUTION = 4096
VELOCITY_UNIT_RPM = 0.229
"""One unit of the velocity registers [rev/min]."""
