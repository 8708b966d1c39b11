"""The real-arm path against the emulator: servo driver through a real pty, injected faults,
the camera stream, colour detection, the real backend's env, calibration and the commands."""

import dataclasses
import ipaddress
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from dcoach.arm.calibration import EXAMPLE_CALIBRATION, Calibration
from dcoach.arm.dynamixel.driver import DynamixelArm
from dcoach.arm.dynamixel.servo_chain import Faults
from dcoach.arm.emulator import ArmEmulator, EmulatorConfig
from dcoach.arm.real import RealBackend
from dcoach.arm.vision import find_colour
from dcoach.errors import DeviceError, ServoFault
from commands import run_here
from emulated_arm import emulated_arm
from sockets import listening_addresses
from dcoach.arm.suite import reaching as reacher

ROOT = Path(__file__).resolve().parents[1]
# The emulator runs in the test's own process, sharing its GIL with the driver's busy wait for
# replies: a longer reply timeout than a USB adapter needs keeps that from timing out on a loaded machine.
CALIBRATION = dataclasses.replace(Calibration.load(EXAMPLE_CALIBRATION), reply_timeout=0.1)


@pytest.fixture
def emulator():
    still = reacher.ReacherTask(reacher.ReacherConfig(object_speed=0.0))  # a still object: no motion blur of time
    with ArmEmulator(still, faults=Faults(), config=EmulatorConfig(fps=30)) as emulated:
        yield emulated


def settle(arm: DynamixelArm, q, seconds=1.0) -> np.ndarray:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        arm.write_goal(q)
        time.sleep(0.02)
    return arm.read_positions()


def read_between_physics_steps(arm: DynamixelArm, emulator: ArmEmulator) -> tuple[np.ndarray, np.ndarray]:
    """The driver's reading and the emulated joints [rad], taken with no physics step between
    them: the arm still settles after power-up, and on a loaded machine the emulation's steps fall
    anywhere in a read's round trip."""
    for _ in range(500):
        with emulator.lock:
            before = emulator.sim.joint_positions().copy()
        read = arm.read_positions()
        with emulator.lock:
            after = emulator.sim.joint_positions().copy()
        if np.array_equal(before, after):
            return read, after
    raise AssertionError("the emulation stepped during each of 500 reads")


def test_connect_round_trip_limits_and_torque_off_at_close(emulator):
    arm = DynamixelArm(CALIBRATION, emulator.port_path)
    servos = list(emulator.chain.servos.values())
    assert all(servo.torque for servo in servos)
    read, emulated = read_between_physics_steps(arm, emulator)
    np.testing.assert_allclose(read, emulated, atol=2e-3)  # within a tick (1.5 mrad)
    target = np.array([0.3, 0.6, 1.4])
    reached = settle(arm, target)
    np.testing.assert_allclose(reached, target, atol=0.02)
    np.testing.assert_allclose(emulator.sim.joint_positions(), target, atol=0.02)
    # The shoulder servo is mounted the other way round: its ticks fall as the angle grows.
    assert servos[1].goal == 2048 - round(0.6 * 4096 / (2 * np.pi))
    sent = arm.write_goal(np.array([0.3, 0.6, 9.0]))  # far past the elbow's limit, and a big step
    assert sent[2] == pytest.approx(1.4 + CALIBRATION.max_step)
    for _ in range(10):
        sent = arm.write_goal(np.array([0.3, 0.6, 9.0]))
    arm.read_positions()  # a round trip: the bus has handled the writes before it
    assert sent[2] == CALIBRATION.joints[2].max and servos[2].goal == CALIBRATION.joints[2].to_ticks(2.5)
    arm.close()
    assert not any(servo.torque for servo in servos)


@pytest.mark.parametrize("fault, counter", [("drop_probability", "timeouts"), ("corrupt_probability", "corrupt"),
                                            ("late_probability", "timeouts")])
def test_flaky_replies_are_retried_and_counted(emulator, fault, counter):
    arm = DynamixelArm(CALIBRATION, emulator.port_path)
    setattr(emulator.faults, fault, 0.05)
    emulator.faults.late_seconds = 0.15  # past the reply timeout
    for _ in range(40):
        arm.write_goal(np.array([0.0, 0.8, 1.8]))
        arm.read_positions()
    assert getattr(arm.counters, counter) > 0 and arm.counters.retries > 0
    arm.close()


def test_a_dead_bus_gives_a_clear_error_in_bounded_time(emulator):
    arm = DynamixelArm(CALIBRATION, emulator.port_path)
    emulator.faults.drop_probability = 1.0
    start = time.monotonic()
    with pytest.raises(DeviceError, match="could not read the present positions .* after 4 tries"):
        arm.read_positions()
    assert time.monotonic() - start < 2.0
    arm.close()


def test_a_hardware_error_stops_the_arm_naming_the_joint_and_the_fault(emulator):
    arm = DynamixelArm(CALIBRATION, emulator.port_path)
    emulator.faults.hardware_errors[CALIBRATION.joints[1].id] = 1 << 5
    with pytest.raises(ServoFault, match=r"the shoulder servo \(id 2\) reports overload; torque is off"):
        arm.read_positions()
    assert not any(servo.torque for servo in emulator.chain.servos.values())
    arm.close()


def test_a_port_that_hangs_up_ends_with_a_clear_error_not_a_hang(emulator):
    arm = DynamixelArm(CALIBRATION, emulator.port_path)
    emulator.hang_up()
    start = time.monotonic()
    with pytest.raises(DeviceError, match="lost|could not"):
        for _ in range(5):
            arm.write_goal(np.array([0.0, 0.8, 1.8]))
            arm.read_positions()
    assert time.monotonic() - start < 3.0
    arm.close()  # torque off cannot reach the servos any more, and says nothing


def test_colour_detection_finds_the_marker_and_object_where_they_project():
    env = reacher.make_env()
    for episode in range(6):
        _, info = env.reset(seed=episode)
        away = np.array([-np.sign(info["teacher_action"][0]) * 0.7, -0.6], dtype=np.float32)  # the arm off the disc
        for _ in range(15):
            env.step(away)
        ee, obj = env.backend.ee_px(), env.backend.object_px()
        frame = env.backend.full_frame()
        assert np.linalg.norm(find_colour(frame, CALIBRATION.object_colour) - obj) < 2.0
        assert np.linalg.norm(find_colour(frame, CALIBRATION.marker_colour) - ee) < 4.0  # the tip hides a bit of it
    env.close()


def test_the_real_backend_env_sees_what_the_emulator_holds(emulator):
    env = reacher.make_env(backend=lambda scene, height: RealBackend(scene, CALIBRATION, height, emulator.stream_url,
                                                                     emulator.port_path))
    observation, info = env.reset(seed=0)
    assert observation.shape == (64, 64, 3) and not env.unwrapped.replayable
    for _ in range(15):  # toward a point away from the object, then hold still
        observation, _, _, _, info = env.step(np.array([-0.6, 0.5], dtype=np.float32))
    time.sleep(0.3)
    observation, _, _, _, info = env.step(np.array([-0.6, 0.5], dtype=np.float32))
    ee_px, object_px = emulator.exact_pixels()
    exact_distance = np.linalg.norm(ee_px - object_px)
    assert abs(info["cost"] * np.hypot(640, 480) - exact_distance) < 3.0
    # The vision teacher: go to where the object is seen.
    object_xy = emulator.sim.body_position("object")[:2]
    np.testing.assert_allclose(info["teacher_action"], env.unwrapped.workspace.point_to_action(object_xy), atol=0.02)
    report = env.unwrapped.backend.report()
    assert len(env.unwrapped.backend.io_seconds) == 16 and report["frames_read"] > 0
    env.close()
    assert not any(servo.torque for servo in emulator.chain.servos.values())


def test_calibration_records_zeros_and_limits_from_moving_the_joints(emulator):
    from tasks.calibrate import calibrate, raw_calibration
    arm = DynamixelArm(raw_calibration(CALIBRATION, emulator.port_path, CALIBRATION.baud, [1, 2, 3]),
                       emulator.port_path, torque=False)
    shown = [(-1.5, 1.2), (-1.0, 1.3), (-2.0, 2.2)]
    home = emulator.scene.home_q
    # A person moves a joint with the others where nothing touches the table: folded as at home,
    # the shoulder's forward range would push the tip through it, and the table pushes back.
    clear = [home, np.array([0.0, 0.0, 0.0]), np.array([0.0, 0.0, 0.0])]
    steps = iter(range(4))
    reads = [0]  # present positions the calibration has read back so far
    read_ticks = arm.read_ticks

    def counted_read():
        ticks = read_ticks()
        reads[0] += 1
        return ticks
    arm.read_ticks = counted_read

    def wait(prompt):
        """The user: moves the joint through `shown` while the samples are taken, then home."""
        step = next(steps)
        poses = []
        for fraction in np.linspace(0, 1, 6) if step < 3 else []:
            q = clear[step].copy()
            q[step] = shown[step][0] + fraction * (shown[step][1] - shown[step][0])
            poses.append(q)
        poses = iter(poses + [home])

        def done():
            q = next(poses, None)
            if q is None:
                return True
            emulator.move_by_hand(q)
            # The hand holds the pose until the bus has been read there (a read that began after
            # the move), however busy the machine: counted, not timed.
            seen, deadline = reads[0] + 2, time.monotonic() + 60
            while reads[0] < seen and time.monotonic() < deadline:
                time.sleep(0.002)
            return False
        return done

    calibration = calibrate(arm, CALIBRATION, wait, lambda text: None)
    arm.close()
    for joint, expected, (low, high) in zip(calibration.joints, CALIBRATION.joints, shown):
        assert abs(joint.zero - expected.zero) <= 1  # a hand holds a joint exactly where it put it
        assert joint.min == pytest.approx(low + 0.05, abs=0.01) and joint.max == pytest.approx(high - 0.05, abs=0.01)
    path = emulator.scene and Path(os.environ.get("TMPDIR", "/tmp")) / f"calibration-{os.getpid()}.toml"
    path.write_text(calibration.to_toml())
    assert Calibration.load(path) == calibration
    path.unlink()


def test_the_commands_teach_on_the_emulator_and_refuse_a_missing_camera(tmp_path, capsys):
    env = dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT))
    with emulated_arm() as arm:
        listening = listening_addresses(arm.process.pid)  # the camera stream, on loopback only
        assert listening and all(ipaddress.ip_address(address).is_loopback for address, _ in listening), listening
        out = tmp_path / "real"
        result = subprocess.run([sys.executable, "-m", "tasks.reacher", *arm.options(), "--teacher", "sim",
                                 "--minutes", "0.05", "--torch-threads", "1", "--quiet", "--out", str(out)],
                                cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)
        assert result.returncode == 0, result.stderr
        summary = json.loads((out / "summary.json").read_text())
        assert summary["steps"] == 30 and summary["teacher_cost"] is None and summary["device"]["frames_read"] > 0
        assert summary["realtime_factor"] < 1.1  # the real world runs in real time, never faster
        pacing = summary["pacing"]  # held to the period by the arm's own pacer, which says how it went
        assert pacing["steps"] == 30 and pacing["period_ms"] == 100 and pacing["overruns"] == summary["overruns"]
        assert "real time:" in result.stdout and "steps overran the 100 ms period" in result.stdout
        missing = run_here(capsys, "tasks.reacher", ["--backend", "real", "--teacher", "sim"])
        assert missing.returncode == 2 and "--backend real needs --camera" in missing.stderr
        simulated = tmp_path / "simulated"  # a session taught in simulation is not resumed on the arm
        tiny = ["--teacher", "sim", "--torch-threads", "1", "--quiet"]
        assert run_here(capsys, "tasks.reacher", [*tiny, "--minutes", "0.02", "--session", str(simulated)]).returncode == 0
        moved = run_here(capsys, "tasks.reacher", [*tiny, *arm.options(), "--minutes", "0.05", "--resume", str(simulated)])
        assert moved.returncode == 2 and f"{simulated} ran in simulation: resume it there" in moved.stderr


def test_a_real_arm_step_that_overruns_its_period_is_counted_and_reported(emulator, capsys):
    env = reacher.make_env(backend=lambda scene, height: RealBackend(scene, CALIBRATION, height, emulator.stream_url,
                                                                     emulator.port_path))
    assert env.unwrapped.paces_itself
    env.reset(seed=0)
    action = np.array([0.0, 0.0], dtype=np.float32)
    env.step(action)
    time.sleep(0.3)  # the control loop stalls for three periods
    env.step(action)
    report = env.unwrapped.pacer.report()
    env.close()
    assert report.steps == 2 and report.overruns >= 1 and report.behind_s >= 0.19
    assert "falling behind real time" in capsys.readouterr().err



def test_the_retry_budget_is_an_option_of_the_teaching_commands(emulator):
    from dcoach.registry import task_spec
    from tasks.session_plan import arm_calibration
    from tasks.teaching_command_line import read_command_line
    request = read_command_line(task_spec("reacher"), ["--teacher", "sim", "--backend", "real", "--bus-retries", "1"])
    calibration = dataclasses.replace(arm_calibration(request.device), reply_timeout=CALIBRATION.reply_timeout)
    assert calibration.retries == 1
    arm = DynamixelArm(calibration, emulator.port_path)
    emulator.faults.drop_probability = 1.0
    with pytest.raises(DeviceError, match="after 2 tries of 100 ms .*--bus-retries N"):
        arm.read_positions()
    arm.close()
    with pytest.raises(SystemExit) as refused:  # one line naming the option, exit 2
        read_command_line(task_spec("reacher"), ["--teacher", "sim", "--backend", "real", "--bus-retries", "-1"])
    assert refused.value.code == 2
