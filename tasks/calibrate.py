"""Write a calibration file for a real arm: servo ids, zero offsets and joint limits.

    python -m tasks.calibrate --port /dev/ttyUSB0 [--baud 1000000] [--ids 1 2 3] [--out arm.toml]

With torque off, you move each joint by hand through its whole range, then put the arm in its
home pose (the model's `home` keyframe: base straight ahead, upper arm and forearm folded as in
assets/arm3dof.xml); the file records each joint's zero offset (the ticks at the model's angle 0)
and its limits (the range you showed, a little inside it, and within the model's). Directions and
colours are taken from --like (default: the example calibration); check them.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import TextIO

import numpy as np

from dcoach.arm.calibration import EXAMPLE_CALIBRATION, Calibration, JointCalibration
from dcoach.arm.dynamixel.control_table import BAUD_RATES
from dcoach.arm.dynamixel.driver import DynamixelArm
from dcoach.arm.model import JOINT_NAMES, load_arm_model
from dcoach.errors import ConfigError, DCoachError
from dcoach.session.cli_config import CommandParser, CompactRawDescriptionHelpFormatter, file_path, given_path, integer_in

LIMIT_MARGIN = 0.05
"""The limits are kept this far inside the range shown [rad]."""
MIN_RANGE_TICKS = 100
"""A joint moved less than this (about 9 degrees) was not moved through its range."""


def raw_calibration(like: Calibration, port: str, baud: int, ids: list[int]) -> Calibration:
    """A calibration that reads raw ticks (zero 0, direction +1) from servos `ids`."""
    joints = tuple(JointCalibration(id=i, zero=0, direction=1, ticks_per_revolution=j.ticks_per_revolution,
                                    min=-1e9, max=1e9) for i, j in zip(ids, like.joints))
    return dataclasses.replace(like, port=port, baud=baud, joints=joints)


def sample_until(arm: DynamixelArm, done: Callable[[], bool], poll: float = 0.01, gap: float = 0.002) -> np.ndarray:
    """Raw ticks (n, 3): every present position the bus returns until done().

    A reader thread reads again `gap` [s] after each reply (a pause that leaves the processor to
    others, a servo or an emulator among them), so that an extreme a joint passes through is
    seen however slowly the caller's loop (or done(), the user's prompt) runs; the caller only
    checks done() every `poll` [s]. A failed read ends the sampling with its error."""
    samples: list[list[int]] = []
    stop = threading.Event()
    failure: list[BaseException] = []

    def read() -> None:
        try:
            while not stop.is_set():
                samples.append(arm.read_ticks())
                stop.wait(gap)
        except BaseException as error:  # handed to the caller's thread
            failure.append(error)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        while not done() and not failure:
            time.sleep(poll)
    finally:
        stop.set()
        reader.join()
    if failure:
        raise failure[0]
    samples.append(arm.read_ticks())
    return np.array(samples)


def calibrate(arm: DynamixelArm, like: Calibration, wait: Callable[[str], Callable[[], bool]],
              say: Callable[[str], None]) -> Calibration:
    """Walk the user through the ranges and the home pose; the new calibration. A joint that
    hardly moved is asked for again.

    wait(prompt) shows the prompt and returns done(): True once the user confirmed; done()
    raises EOFError once the user's input has ended (then ConfigError says what was missing)."""
    arm.set_torque(False)
    model = load_arm_model()
    home_q = model.key("home").qpos
    ranges = []
    for index, name in enumerate(JOINT_NAMES):
        prompt = f"Move the {name} joint slowly through its whole range, then press Enter"
        problem = f"the input ended before the {name} joint was moved: nothing was written"
        while True:
            try:
                ticks = sample_until(arm, wait(prompt))
            except EOFError:
                raise ConfigError(problem) from None
            low, high = int(ticks[:, index].min()), int(ticks[:, index].max())
            if high - low >= MIN_RANGE_TICKS:
                break
            hint = f"the {name} joint hardly moved (ticks {low} .. {high})"
            problem = f"{hint}: move it by hand through its whole range before pressing Enter; nothing was written"
            say(f"  {hint}: move it by hand through its whole range, then press Enter again (Ctrl-C stops)")
        ranges.append((low, high))
        say(f"  {name}: ticks {low} .. {high}")
    try:
        home = sample_until(arm, wait("Put the arm in its home pose, then press Enter"))[-1]
    except EOFError:
        raise ConfigError("the input ended before the arm was put in its home pose: nothing was written") from None
    joints = []
    for index, (name, template) in enumerate(zip(JOINT_NAMES, like.joints)):
        per_radian = template.ticks_per_revolution / (2 * math.pi)
        zero = int(round(home[index] - template.direction * home_q[index] * per_radian))
        joint = dataclasses.replace(template, id=arm.ids[index], zero=zero, min=-1e9, max=1e9)
        shown = sorted(joint.to_angle(t) for t in ranges[index])
        low, high = model.jnt_range[index]
        joints.append(dataclasses.replace(joint, min=round(max(shown[0] + LIMIT_MARGIN, low), 4),
                                          max=round(min(shown[1] - LIMIT_MARGIN, high), 4)))
        say(f"  {name}: zero {zero} ticks, limits {joints[-1].min:+.3f} .. {joints[-1].max:+.3f} rad")
    return dataclasses.replace(like, port=arm.port_name, baud=like.baud, joints=tuple(joints))


def line_waiter(stream: TextIO, out: TextIO) -> Callable[[str], Callable[[], bool]]:
    """wait(prompt) for `calibrate`: done once a line is read from `stream`; EOFError once the
    stream has ended."""
    def wait(prompt: str) -> Callable[[], bool]:
        print(prompt, file=out, flush=True)
        entered = threading.Event()
        line: list[str] = []
        threading.Thread(target=lambda: (line.append(stream.readline()), entered.set()), daemon=True).start()

        def done() -> bool:
            if entered.is_set() and line == [""]:
                raise EOFError("the input ended")
            return entered.is_set()
        return done
    return wait


def main(argv: list[str] | None = None, stdin: TextIO | None = None) -> None:
    summary, details = __doc__.split("\n\n", 1)  # the summary once, above the options; the rest below
    rates = ", ".join(map(str, sorted(BAUD_RATES.values())))
    parser = CommandParser(prog="python -m tasks.calibrate", description=summary,
                           epilog=f"{details}\n--baud: one of {rates}.",
                           short_usage="--port PORT [--out FILE] [options]",
                           formatter_class=CompactRawDescriptionHelpFormatter)
    parser.add_argument("--port", required=True, help="the servo bus (e.g. /dev/ttyUSB0)")
    parser.add_argument("--baud", type=int, default=None, choices=sorted(BAUD_RATES.values()), metavar="BAUD",
                        help="the bus's baud rate (default: --like's)")
    parser.add_argument("--ids", type=integer_in(0, 252, "a Dynamixel id from 0 to 252"), nargs=3, default=None,
                        metavar="ID",
                        help=f"servo ids of {', '.join(JOINT_NAMES)} (default: --like's)")
    parser.add_argument("--like", type=given_path, default=EXAMPLE_CALIBRATION, metavar="FILE",
                        help="copy directions, ticks, safety and colours from it (default: the example)")
    parser.add_argument("--out", type=file_path, default=Path("calibration.toml"), metavar="FILE",
                        help="file to write (default: calibration.toml)")
    args = parser.parse_args(argv)
    if args.ids is not None and len(set(args.ids)) != len(args.ids):
        parser.error(f"argument --ids: each joint's servo needs its own id, got {' '.join(map(str, args.ids))}")
    try:
        like = Calibration.load(args.like)
        ids = args.ids or [joint.id for joint in like.joints]
        arm = DynamixelArm(raw_calibration(like, args.port, args.baud or like.baud, ids), args.port, torque=False)
    except DCoachError as error:
        parser.error(str(error))
    try:
        calibration = calibrate(arm, dataclasses.replace(like, baud=args.baud or like.baud),
                                line_waiter(stdin or sys.stdin, sys.stdout), print)
    except DCoachError as error:
        parser.error(str(error))
    except KeyboardInterrupt:
        print(f"{parser.prog}: stopped (Ctrl-C): nothing was written", file=sys.stderr)
        raise SystemExit(130) from None
    finally:
        arm.close()
    args.out.write_text(calibration.to_toml())
    print(f"wrote {args.out}: check the directions (a joint's angle must grow as in the model) and the colours")


if __name__ == "__main__":
    main()
