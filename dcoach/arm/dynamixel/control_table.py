"""The X-series control table addresses the testbed uses (XM430, XL430 and kin)."""

MODEL_NUMBER = 0          # 2 bytes
FIRMWARE_VERSION = 6      # 1 byte
ID = 7                    # 1 byte
TORQUE_ENABLE = 64        # 1 byte: 1 on, 0 off
HARDWARE_ERROR_STATUS = 70  # 1 byte: see protocol.HARDWARE_ERROR_BITS
GOAL_POSITION = 116       # 4 bytes [ticks]
PRESENT_POSITION = 132    # 4 bytes [ticks]
TABLE_SIZE = 147

XM430_W350 = 1020
"""Model number the emulator answers pings with."""
