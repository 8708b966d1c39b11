"""A real arm's calibration file (TOML): the serial bus, each joint's servo, the safety limits,
and the colours by which the camera finds the object and the end-effector marker.

See dcoach/arm/assets/calibration.example.toml (which matches `python -m tasks.emulate`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dcoach.arm.model import ASSETS_DIR, JOINT_NAMES
from dcoach.config_io import read_toml
from dcoach.errors import ConfigError

EXAMPLE_CALIBRATION = ASSETS_DIR / "calibration.example.toml"
"""An example calibration: the emulator's servos (python -m tasks.emulate) are calibrated so."""


@dataclass(frozen=True)
class JointCalibration:
    """One joint's servo: id, how ticks map to the model's angle, and its limits."""

    id: int
    """Servo id on the bus (1-252)."""
    zero: int
    """Ticks at the model's joint angle 0."""
    direction: int = 1
    """+1 if ticks grow with the model's angle, -1 if they fall."""
    ticks_per_revolution: int = 4096
    min: float = -math.pi
    """Lowest allowed angle [rad] (the model's angle)."""
    max: float = math.pi
    """Highest allowed angle [rad]."""

    def __post_init__(self) -> None:
        if not 0 <= self.id <= 252:
            raise ConfigError(f"servo id must lie in 0..252, got {self.id}")
        if self.direction not in (-1, 1):
            raise ConfigError(f"direction must be 1 or -1, got {self.direction}")
        if self.ticks_per_revolution <= 0:
            raise ConfigError(f"ticks_per_revolution must be > 0, got {self.ticks_per_revolution}")
        if not self.min < self.max:
            raise ConfigError(f"joint limits need min < max, got {self.min}, {self.max}")

    def to_ticks(self, angle: float) -> int:
        return int(round(self.zero + self.direction * angle * self.ticks_per_revolution / (2 * math.pi)))

    def to_angle(self, ticks: int) -> float:
        return (ticks - self.zero) * self.direction * 2 * math.pi / self.ticks_per_revolution


@dataclass(frozen=True)
class ColourRange:
    """Pixels whose HSV (OpenCV's: H 0-179, S and V 0-255) lies within any of `ranges`."""

    ranges: tuple[tuple[int, int, int, int, int, int], ...]
    """(h_low, s_low, v_low, h_high, s_high, v_high) each; red needs two (it wraps round H = 0)."""
    min_pixels: int = 20
    """Fewer matching pixels than this in the full frame: not seen."""

    def __post_init__(self) -> None:
        if not self.ranges or any(len(r) != 6 for r in self.ranges):
            raise ConfigError(f"a colour needs ranges of 6 numbers (h, s, v low; h, s, v high), got {self.ranges}")


@dataclass(frozen=True)
class Calibration:
    """Everything the real backend needs to know about one arm and its camera."""

    port: str
    baud: int
    joints: tuple[JointCalibration, ...]
    """One per joint, in JOINT_NAMES order (base_yaw, shoulder, elbow)."""
    object_colour: ColourRange
    marker_colour: ColourRange
    max_step: float = 0.25
    """Safety: the most a joint target may change in one control step [rad]."""
    retries: int = 3
    """A timed-out or corrupt exchange is tried this many more times before the arm is stopped."""
    settle_seconds: float = 3.0
    """At a reset, the longest wait for the arm to reach home [s]."""
    reply_timeout: float = 0.035
    """How long to wait for a status packet [s] (dynamixel-sdk's default for a USB adapter: about
    35 ms; an emulator on a loaded machine may need more)."""

    def __post_init__(self) -> None:
        if len(self.joints) != len(JOINT_NAMES):
            raise ConfigError(f"the calibration needs {len(JOINT_NAMES)} joints ({', '.join(JOINT_NAMES)})")
        if len({joint.id for joint in self.joints}) != len(self.joints):
            raise ConfigError(f"servo ids must differ, got {[joint.id for joint in self.joints]}")
        if self.max_step <= 0 or self.retries < 0 or self.baud <= 0 or self.reply_timeout <= 0:
            raise ConfigError("max_step, baud and reply_timeout must be > 0 and retries >= 0")

    @property
    def lower(self) -> np.ndarray:
        return np.array([joint.min for joint in self.joints])

    @property
    def upper(self) -> np.ndarray:
        return np.array([joint.max for joint in self.joints])

    @classmethod
    def load(cls, path: str | Path) -> "Calibration":
        path = Path(path)
        data = read_toml(path, "calibration file", " (write one with python -m tasks.calibrate)")
        try:
            joints = tuple(JointCalibration(**data["joints"][name]) for name in JOINT_NAMES)
            colours = data["colours"]
            return cls(port=str(data["serial"]["port"]), baud=int(data["serial"]["baud"]), joints=joints,
                       object_colour=_colour(colours["object"]), marker_colour=_colour(colours["marker"]),
                       **data.get("safety", {}))
        except KeyError as error:
            raise ConfigError(f"calibration file {path} lacks {error}; see dcoach/arm/assets/calibration.example.toml") from None
        except TypeError as error:
            raise ConfigError(f"calibration file {path}: {error}") from None

    def to_toml(self) -> str:
        lines = ["# Calibration of a 3-DoF Dynamixel arm (written by python -m tasks.calibrate).",
                 "[serial]", f'port = "{self.port}"', f"baud = {self.baud}", "",
                 "[safety]", f"max_step = {self.max_step}  # rad per control step", f"retries = {self.retries}",
                 f"settle_seconds = {self.settle_seconds}", f"reply_timeout = {self.reply_timeout}", ""]
        for name, joint in zip(JOINT_NAMES, self.joints):
            lines += [f"[joints.{name}]", f"id = {joint.id}", f"zero = {joint.zero}  # ticks at angle 0",
                      f"direction = {joint.direction}", f"ticks_per_revolution = {joint.ticks_per_revolution}",
                      f"min = {joint.min:.4f}  # rad", f"max = {joint.max:.4f}", ""]
        for name, colour in (("object", self.object_colour), ("marker", self.marker_colour)):
            ranges = ", ".join("[" + ", ".join(str(v) for v in r) + "]" for r in colour.ranges)
            lines += [f"[colours.{name}]  # HSV, OpenCV scale: h 0-179, s and v 0-255",
                      f"ranges = [{ranges}]", f"min_pixels = {colour.min_pixels}", ""]
        return "\n".join(lines)


def _colour(table: dict) -> ColourRange:
    return ColourRange(ranges=tuple(tuple(int(v) for v in r) for r in table["ranges"]),
                       min_pixels=int(table.get("min_pixels", 20)))
