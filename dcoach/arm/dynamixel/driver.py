"""The arm's servos over Dynamixel Protocol 2.0, through ROBOTIS's dynamixel-sdk.

Connect pings every servo and enables torque; each control step writes the goal positions with
one sync write and reads the present positions with one sync read. Safety is always on: targets
are clamped to the calibrated limits and to a bounded change per step, torque is disabled at
close (and at interpreter exit, whatever ended the program), and a servo's hardware error bits
stop the arm with a message naming the joint and the fault. Servos hold their last goal by
themselves if the control loop stalls.
"""

from __future__ import annotations

import atexit
import select
import termios
import time
from dataclasses import dataclass

import dynamixel_sdk as sdk
import numpy as np
import serial

from dcoach.arm.calibration import Calibration
from dcoach.arm.dynamixel import control_table as table
from dcoach.arm.dynamixel.protocol import ERROR_ALERT, HARDWARE_ERROR_BITS
from dcoach.arm.model import JOINT_NAMES
from dcoach.errors import DeviceError, ServoFault


PORT_ERRORS = (serial.SerialException, OSError, termios.error)
"""What a serial port that went away raises (termios.error is no OSError)."""


def describe_hardware_error(bits: int) -> str:
    names = [name for bit, name in HARDWARE_ERROR_BITS.items() if bits & (1 << bit)]
    return ", ".join(names) or f"hardware error bits {bits:#04x}"


@dataclass
class BusCounters:
    """Faults met on the bus, for the session summary."""

    timeouts: int = 0
    corrupt: int = 0
    retries: int = 0

    def as_dict(self) -> dict[str, int]:
        return {"bus_timeouts": self.timeouts, "bus_corrupt_packets": self.corrupt, "bus_retries": self.retries}


class _PortHandler(sdk.PortHandler):
    """dynamixel-sdk's port with the reply timeout of the calibration instead of its fixed latency."""

    def __init__(self, port_name: str, reply_timeout: float):
        super().__init__(port_name)
        self.reply_timeout_ms = 1e3 * reply_timeout

    def readPort(self, length: int) -> bytes:  # noqa: N802 (the SDK's name)
        """As the SDK's, but when nothing has arrived it waits up to 1 ms for bytes (releasing the
        GIL) instead of returning at once: the SDK polls in a tight loop while it waits for a reply,
        which would otherwise take a whole core (and starve an emulator in the same process)."""
        try:
            if not self.ser.in_waiting:
                select.select([self.ser.fileno()], [], [], 0.001)
        except (ValueError, TypeError):
            pass
        return super().readPort(length)

    def setPacketTimeout(self, packet_length: int) -> None:  # noqa: N802 (the SDK's name)
        self.packet_start_time = self.getCurrentTime()
        self.packet_timeout = self.tx_time_per_byte * packet_length + self.reply_timeout_ms


class DynamixelArm:
    """Three servos (base yaw, shoulder, elbow) on one Protocol 2.0 bus."""

    def __init__(self, calibration: Calibration, port: str | None = None, torque: bool = True):
        """Open the port, ping every servo and (unless torque is False, for calibration) enable torque."""
        self.calibration = calibration
        self.port_name = port or calibration.port
        self.counters = BusCounters()
        self.port = _PortHandler(self.port_name, calibration.reply_timeout)
        self.packets = sdk.PacketHandler(2.0)
        self.ids = [joint.id for joint in calibration.joints]
        self.last_target: np.ndarray | None = None
        self.torque_on = False
        self._open = False
        try:
            opened = self.port.openPort() and self.port.setBaudRate(calibration.baud)
        except PORT_ERRORS as error:
            raise DeviceError(f"cannot open the servo port {self.port_name}: {error}") from None
        if not opened:
            raise DeviceError(f"cannot open the servo port {self.port_name} at {calibration.baud} baud")
        self._open = True
        atexit.register(self.close)
        self.writer = sdk.GroupSyncWrite(self.port, self.packets, table.GOAL_POSITION, 4)
        try:
            for name, servo_id in zip(JOINT_NAMES, self.ids):
                self._exchange(lambda: self.packets.ping(self.port, servo_id)[1:], f"ping the {name} servo (id {servo_id})")
            self.set_torque(torque)
        except Exception:
            self.close()
            raise

    # -- one exchange, retried ----------------------------------------------------------------------
    def _exchange(self, attempt, what: str, joint: int | None = None):
        """Run `attempt() -> (..., comm_result, error_byte)` until it succeeds, at most 1 + retries
        times; count timeouts and corrupt replies; check the error byte for hardware faults."""
        for tries in range(self.calibration.retries + 1):
            try:
                *value, result, error = attempt()
            except PORT_ERRORS as lost:
                self._lost(lost)
            if result == sdk.COMM_SUCCESS:
                if error & ERROR_ALERT:
                    self._fault(joint if joint is not None else 0)
                return value[0] if value else None
            if result == sdk.COMM_RX_TIMEOUT:
                self.counters.timeouts += 1
            elif result == sdk.COMM_RX_CORRUPT:
                self.counters.corrupt += 1
            elif result == sdk.COMM_PORT_BUSY:
                self.port.is_using = False
            if tries < self.calibration.retries:
                self.counters.retries += 1
                self._discard_input()
        raise DeviceError(f"could not {what} on {self.port_name}: {self.packets.getTxRxResult(result)} after "
                          f"{self.calibration.retries + 1} tries of {1000 * self.calibration.reply_timeout:.0f} ms "
                          "(more: --bus-retries N, or the calibration's retries and reply_timeout)")

    def _discard_input(self, quiet: float = 0.005, longest: float = 0.1) -> None:
        """Drop what still arrives from a failed exchange (the rest of a corrupt reply, a late one)
        until the line has been quiet for `quiet` [s] (at most `longest` [s]), before trying again."""
        deadline = time.monotonic() + longest
        try:
            while time.monotonic() < deadline:
                time.sleep(quiet)
                if not self.port.ser.in_waiting:
                    return
                self.port.ser.reset_input_buffer()
        except (*PORT_ERRORS, AttributeError):
            pass

    def _lost(self, error: Exception):
        self._open = False
        self.torque_on = False
        raise DeviceError(f"the servo port {self.port_name} was lost ({error}); the arm is stopped") from None

    def _fault(self, joint: int):
        """A servo's status raised the alert bit: read which fault, stop the arm, say so."""
        servo_id = self.ids[joint]
        try:
            bits, result, _ = self.packets.read1ByteTxRx(self.port, servo_id, table.HARDWARE_ERROR_STATUS)
        except PORT_ERRORS:
            bits, result = 0, -1
        fault = describe_hardware_error(bits) if result == sdk.COMM_SUCCESS else "a hardware error"
        self.set_torque(False, check=False)
        raise ServoFault(f"the {JOINT_NAMES[joint]} servo (id {servo_id}) reports {fault}; torque is off on every "
                         "joint: clear the fault (power-cycle or reboot the servo) before going on")

    # -- torque -------------------------------------------------------------------------------------
    def set_torque(self, on: bool, check: bool = True) -> None:
        for joint, servo_id in enumerate(self.ids):
            def attempt(servo_id=servo_id):
                return self.packets.write1ByteTxRx(self.port, servo_id, table.TORQUE_ENABLE, int(on))
            if check:
                self._exchange(attempt, f"switch torque {'on' if on else 'off'} on {JOINT_NAMES[joint]}", joint)
            else:
                try:
                    attempt()
                except PORT_ERRORS:
                    return
        self.torque_on = on

    # -- the control step -----------------------------------------------------------------------------
    def safe_target(self, q: np.ndarray) -> np.ndarray:
        """q (3,) [rad] clamped to the calibrated limits and, after the first, to max_step from the last."""
        calibration = self.calibration
        q = np.clip(np.asarray(q, dtype=np.float64), calibration.lower, calibration.upper)
        if self.last_target is not None:
            q = np.clip(q, self.last_target - calibration.max_step, self.last_target + calibration.max_step)
        return q

    def write_goal(self, q: np.ndarray) -> np.ndarray:
        """Send joint targets q (3,) [rad] (made safe first) in one sync write; returns what was sent."""
        if not self._open:
            raise DeviceError(f"the servo port {self.port_name} is closed")
        q = self.safe_target(q)
        self.writer.clearParam()
        for joint, angle in zip(self.calibration.joints, q):
            self.writer.addParam(joint.id, int(joint.to_ticks(angle)).to_bytes(4, "little", signed=True))

        def attempt():
            return None, self.writer.txPacket(), 0
        self._exchange(attempt, "write the goal positions")
        self.last_target = q
        return q

    def read_positions(self) -> np.ndarray:
        """Present joint angles (3,) [rad], from one sync read (each servo's reply checked for faults)."""
        if not self._open:
            raise DeviceError(f"the servo port {self.port_name} is closed")
        param = bytes(self.ids)
        angles = np.zeros(len(self.ids))

        def attempt():
            result = self.packets.syncReadTx(self.port, table.PRESENT_POSITION, 4, list(param), len(param), False)
            if result != sdk.COMM_SUCCESS:
                return None, result, 0
            replies = []
            for servo_id in self.ids:
                data, result, error = self.packets.readRx(self.port, servo_id, 4)
                if result != sdk.COMM_SUCCESS:
                    return None, result, 0
                replies.append((data, error))
            return replies, sdk.COMM_SUCCESS, 0

        replies = self._exchange(attempt, "read the present positions")
        for joint, (data, error) in enumerate(replies):
            if error & ERROR_ALERT:
                self._fault(joint)
            angles[joint] = self.calibration.joints[joint].to_angle(int.from_bytes(bytes(data[:4]), "little", signed=True))
        return angles

    def read_ticks(self) -> list[int]:
        """Present positions in raw ticks (for calibration)."""
        return [self.calibration.joints[j].to_ticks(angle) for j, angle in enumerate(self.read_positions())]

    def close(self) -> None:
        """Torque off on every joint, then close the port (safe to call more than once)."""
        if not self._open:
            return
        try:
            self.set_torque(False, check=False)
        finally:
            self._open = False
            try:
                self.port.closePort()
            except PORT_ERRORS:
                pass
            atexit.unregister(self.close)

    def wait_until_reached(self, q: np.ndarray, tolerance: float = 0.03, timeout: float = 3.0) -> np.ndarray:
        """Command q and wait until every joint is within `tolerance` [rad] or `timeout` [s] passed;
        returns the last reading. Moves in max_step increments (the safety limit)."""
        deadline = time.monotonic() + timeout
        reading = self.read_positions()
        while True:
            self.write_goal(q)
            time.sleep(0.02)
            reading = self.read_positions()
            if np.all(np.abs(reading - np.asarray(q)) < tolerance) or time.monotonic() > deadline:
                return reading
