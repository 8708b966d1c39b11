"""An emulated arm to teach with --backend real when there is no hardware.

    python -m tasks.emulate [--scene reacher|pusher] [--fps 20] [--hand] [fault flags]
    python -m tasks.emulate --bench [--ids 1 2 3] [--baud 57600] [fault flags]

Opens a pseudo-terminal that answers Dynamixel Protocol 2.0 packets as a chain of three servos
would, moving the MuJoCo arm of the scene with the goal positions it receives, and serves the
scene's overhead camera as an MJPEG stream on a loopback port. It prints what to pass to
--port and --camera, and runs until Ctrl-C. Its servos are calibrated as
dcoach/arm/assets/calibration.example.toml says. With --hand, each line typed on its standard input
moves the arm by hand while the servos' torque is off ('sweep JOINT': the joint through its whole
range; 'home': the home pose), so that tasks.calibrate can be tried without hardware. With --bench,
servos alone on the pty (no arm, no camera) at their factory settings: for ROBOTIS's example
programs and your own tools.
"""

from __future__ import annotations

import argparse
import signal
import sys
import textwrap
import threading
import time
from typing import TextIO

from dcoach.arm.dynamixel.bench import ServoBench
from dcoach.arm.dynamixel.control_table import BAUD_RATES
from dcoach.arm.dynamixel.protocol import HARDWARE_ERROR_BITS
from dcoach.arm.dynamixel.servo_chain import Faults
from dcoach.arm.emulator import HAND_SPEED, ArmEmulator, EmulatorConfig
from dcoach.arm.model import JOINT_NAMES
from dcoach.errors import ConfigError
from dcoach.session.cli_config import CommandParser, CompactRawDescriptionHelpFormatter, integer_in, number_above
from dcoach.registry import TASKS, task_spec

FAULT_NAMES = {name.split()[0]: bit for bit, name in HARDWARE_ERROR_BITS.items()}
"""--servo-error fault names: input, overheating, motor, electrical, overload."""

HAND_USAGE = f"type 'sweep JOINT' (JOINT: {', '.join(JOINT_NAMES)}) or 'home', then Enter"
"""What --hand reads on standard input."""


def parse_servo_error(text: str) -> tuple[str, int, float]:
    """'JOINT:FAULT[@SECONDS]' -> (joint, Hardware Error Status bits, seconds after start)."""
    try:
        joint, rest = text.split(":", 1)
        fault, _, after = rest.partition("@")
        seconds = float(after) if after else 0.0
    except ValueError:
        raise argparse.ArgumentTypeError(f"--servo-error takes JOINT:FAULT[@SECONDS], got {text!r}") from None
    if joint not in JOINT_NAMES:
        raise argparse.ArgumentTypeError(f"unknown joint {joint!r}; joints: {', '.join(JOINT_NAMES)}")
    if fault not in FAULT_NAMES:
        raise argparse.ArgumentTypeError(f"unknown fault {fault!r}; faults: {', '.join(FAULT_NAMES)}")
    return joint, 1 << FAULT_NAMES[fault], seconds


def probability(text: str) -> float:
    value = float(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"a probability lies in [0, 1], got {value}")
    return value


def build_parser() -> argparse.ArgumentParser:
    summary, details = __doc__.split("\n\n", 1)  # the summary once, above the options; the rest below
    # what does not fit an option's one line of --help, after the description
    notes = textwrap.fill(f"--hand: {HAND_USAGE}. --servo-error JOINT:FAULT[@SECONDS]: JOINT is one of "
                          f"{', '.join(JOINT_NAMES)} (on a bench: the --ids in this order), FAULT one of "
                          f"{', '.join(FAULT_NAMES)}; at once, or SECONDS after the start. --baud: one of "
                          f"{', '.join(str(rate) for rate in sorted(BAUD_RATES.values()))}.", 99)
    scenes = [name for name, spec in TASKS.items() if spec.make_task is not None]
    parser = CommandParser(prog="python -m tasks.emulate", description=summary, epilog=f"{details}\n{notes}",
                           short_usage="[--scene reacher|pusher] [options]",
                           formatter_class=CompactRawDescriptionHelpFormatter)
    parser.add_argument("--scene", choices=scenes, default="reacher", metavar="SCENE",
                        help=f"the task's scene: {' or '.join(scenes)} (default: reacher)")
    parser.add_argument("--fps", type=number_above(0), default=20.0, help="camera frames per second (default: 20)")
    parser.add_argument("--http-port", type=integer_in(0, 65535, "a port from 0 to 65535 (0: any free one)"), default=0,
                        metavar="PORT", help="the stream's loopback port (default: any free one)")
    parser.add_argument("--seed", type=integer_in(0), default=0, metavar="N",
                        help="seed of the object's motion and of the faults (default: 0)")
    parser.add_argument("--hand", action="store_true",
                        help="move the arm by hand from standard input, torque off (see below)")
    parser.add_argument("--hand-speed", type=number_above(0), default=HAND_SPEED, metavar="RAD_PER_S",
                        help="how fast the hand turns a joint (default: %(default)s rad/s)")
    bench = parser.add_argument_group("servos on a bench (no arm, no camera)")
    bench.add_argument("--bench", action="store_true", help="emulate the servos alone, free to turn")
    bench.add_argument("--ids", type=integer_in(0, 252, "a Dynamixel id from 0 to 252, the ids separated by spaces (1 2 3)"),
                       nargs="+", default=[1, 2, 3],
                       metavar="ID", help="the bench's servo ids, base to elbow (default: 1 2 3)")
    bench.add_argument("--baud", type=int, default=57600, choices=sorted(BAUD_RATES.values()), metavar="BAUD",
                       help="the bench servos' baud rate (default: 57600, the factory's)")
    faults = parser.add_argument_group("fault injection")
    faults.add_argument("--drop-replies", type=probability, default=0.0, metavar="P",
                        help="drop each status packet with probability P")
    faults.add_argument("--corrupt-replies", type=probability, default=0.0, metavar="P",
                        help="send each status packet with a wrong CRC with probability P")
    faults.add_argument("--late-replies", type=probability, default=0.0, metavar="P",
                        help="answer late (--late-seconds) with probability P")
    faults.add_argument("--late-seconds", type=number_above(0, inclusive=True), default=0.1, metavar="SECONDS",
                        help="how late a late reply is (default: 0.1)")
    faults.add_argument("--servo-error", type=parse_servo_error, action="append", default=[],
                        metavar="JOINT:FAULT[@SECONDS]", help="raise a hardware error on a joint's servo (see below)")
    faults.add_argument("--hang-up-after", type=number_above(0, inclusive=True), default=None, metavar="SECONDS",
                        help="close the port after SECONDS, as an unplugged adapter would")
    return parser


def read_hand_moves(emulator: ArmEmulator, speed: float, stream: TextIO) -> None:
    """--hand: make each line of `stream` a hand's move of the arm ('sweep JOINT' or 'home'), saying
    what was done or why not, until the stream ends."""
    for line in stream:
        words = line.split()
        try:
            if len(words) == 2 and words[0] == "sweep":
                low, high = emulator.sweep_by_hand(words[1], speed)
                print(f"hand: swept {words[1]} through {low:+.2f} .. {high:+.2f} rad and put the arm back", flush=True)
            elif words == ["home"]:
                emulator.home_by_hand(speed)
                print("hand: the arm is in its home pose", flush=True)
            elif words:
                print(f"hand: unknown move {line.strip()!r}; {HAND_USAGE}", flush=True)
        except ConfigError as error:
            print(f"hand: {error}", flush=True)


def main(argv: list[str] | None = None) -> None:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.bench and len(set(args.ids)) != len(args.ids):
        parser.error(f"argument --ids: each servo needs its own id, got {' '.join(map(str, args.ids))}")
    if args.bench and args.hand:
        parser.error("--hand moves the arm, and --bench has none: use one or the other")
    faults = Faults(drop_probability=args.drop_replies, corrupt_probability=args.corrupt_replies,
                    late_probability=args.late_replies, late_seconds=args.late_seconds)
    stop = threading.Event()
    # Each stops it (SIGHUP: its terminal closed), even where the shell started it in the
    # background with SIGINT ignored; its threads, port and stream end with it. Installed before
    # the banner says "Ctrl-C stops it", so that a signal sent on seeing it is never missed.
    for number in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(number, lambda *_: stop.set())
    if args.bench:
        emulator = ServoBench(args.ids, args.baud, faults, args.seed).start()
        ids = args.ids
        print(f"servos on a bench: ids {' '.join(map(str, ids))} at {args.baud} baud on {emulator.port_path}\n"
              "Ctrl-C stops it.", flush=True)
    else:
        spec = task_spec(args.scene)
        emulator = ArmEmulator(spec.make_task(spec.task_config()), faults=faults,
                               config=EmulatorConfig(fps=args.fps, http_port=args.http_port, seed=args.seed))
        try:
            emulator.start()
        except OSError as error:  # the port is taken, or needs privileges
            emulator.stop()
            parser.error(f"argument --http-port: cannot listen on {args.http_port} ({error.strerror}): give another "
                         "port, or 0 for any free one")
        ids = [joint.id for joint in emulator.calibration.joints]
        print(f"emulated arm ({args.scene}): servos on {emulator.port_path}, camera at {emulator.stream_url}\n"
              f"  python -m tasks.{args.scene} --backend real --port {emulator.port_path} "
              f"--camera {emulator.stream_url} --teacher sim\nCtrl-C stops it.", flush=True)
        if args.hand:
            print(f"hand: {HAND_USAGE}", flush=True)
            threading.Thread(target=read_hand_moves, args=(emulator, args.hand_speed, sys.stdin), daemon=True).start()
    start = time.monotonic()
    pending = sorted(args.servo_error, key=lambda item: item[2])
    try:
        while not stop.is_set():
            elapsed = time.monotonic() - start
            while pending and pending[0][2] <= elapsed:
                joint, bits, _ = pending.pop(0)
                servo_id = ids[min(JOINT_NAMES.index(joint), len(ids) - 1)]
                faults.hardware_errors[servo_id] = faults.hardware_errors.get(servo_id, 0) | bits
                print(f"fault: the {joint} servo (id {servo_id}) now reports hardware error bits {bits:#04x}", flush=True)
            if args.hang_up_after is not None and elapsed >= args.hang_up_after and not emulator.hung_up:
                emulator.hang_up()
                print("fault: the port hung up", flush=True)
            stop.wait(0.05)
    finally:
        emulator.stop()
    frames = "" if args.bench else f", {emulator.frames_served} frames served"
    print(f"stopped after {time.monotonic() - start:.0f} s: {emulator.chain.packets_handled} packets answered{frames}",
          file=sys.stderr)


if __name__ == "__main__":
    main()
