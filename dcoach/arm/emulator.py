"""An emulated arm: a chain of Dynamixel servos on a pseudo-terminal that moves the MuJoCo arm,
and the scene's overhead camera served as an MJPEG stream on a loopback port.

Its servos are XM430-W350s as the e-manual describes them (dynamixel/servo.py: the whole control
table, every Protocol 2.0 instruction), set up as a careful builder would (the calibration's ids
and baud rate, position limits at the joints' ends); they drive the simulated joints (in real
time) and report what the joints do. It can inject faults: dropped replies, corrupt CRCs, late replies, a
servo's hardware error bits, a port that hangs up. The task's world goes on by itself (the
reacher's object keeps moving; a pushed-out puck is put back), as a real table's would. With the
servos' torque off, a hand can turn the joints (`move_by_hand`, `sweep_by_hand`, `home_by_hand`),
as a person calibrating the arm does.
"""

from __future__ import annotations

import http.server
import io
import threading
import time
from dataclasses import dataclass

import mujoco
import numpy as np
import PIL.Image

from dcoach.arm.calibration import EXAMPLE_CALIBRATION, Calibration
from dcoach.arm.dynamixel import control_table as table
from dcoach.arm.dynamixel.pty_bus import PtyBus
from dcoach.arm.dynamixel.servo_chain import Faults, ServoChain
from dcoach.arm.suite.base import ArmTask
from dcoach.arm.model import JOINT_NAMES, OBJECT_BODY, load_scene
from dcoach.arm.sim import SimBackend
from dcoach.arm.workspace import Workspace
from dcoach.errors import ConfigError

HAND_SPEED = 1.0
"""How fast a hand turns a joint [rad/s] (sweep_by_hand, home_by_hand)."""
HAND_PAUSE_SECONDS = 0.3
"""A hand rests this long at each end of a joint's range [s]."""
HAND_STEP_SECONDS = 0.01
"""Wall time between the hand's small moves [s]."""


@dataclass(frozen=True)
class EmulatorConfig:
    """How the emulator runs."""

    fps: float = 20.0
    """Camera frames per second served."""
    physics_period: float = 0.005
    """Wall seconds between physics updates (the simulation follows the wall clock)."""
    jpeg_quality: int = 90
    http_port: int = 0
    """Loopback port of the MJPEG stream (0: any free port)."""
    seed: int = 0


class ArmEmulator:
    """Servos on a pty plus an MJPEG camera, over a MuJoCo scene of `task`. Start with `start()`."""

    def __init__(self, task: ArmTask, calibration: Calibration | None = None, faults: Faults | None = None,
                 config: EmulatorConfig = EmulatorConfig()):
        self.task = task
        self.config = config
        self.calibration = calibration or Calibration.load(EXAMPLE_CALIBRATION)
        self.scene = load_scene(task.scene_file)
        self.sim = SimBackend(self.scene)
        self.workspace = Workspace.from_model(self.scene.model, task.ee_height)
        task.bind(self.scene, self.workspace)
        self.rng = np.random.default_rng(config.seed)
        self.sim.reset(self.scene.home_q)
        task.reset(self.sim, self.workspace, self.rng)
        self.faults = faults or Faults()
        self.chain = ServoChain([joint.id for joint in self.calibration.joints], self.faults,
                                np.random.default_rng(config.seed + 1), baud=self.calibration.baud)
        self.lock = threading.Lock()
        self._held = np.full(len(JOINT_NAMES), np.nan)  # where each joint without torque is held [rad]
        self._clock = time.monotonic()
        self._write_present()
        for servo, joint, (low, high) in zip(self.chain.bus, self.calibration.joints,
                                             self.scene.model.jnt_range[self.sim.qpos_index]):
            servo.set(table.GOAL_POSITION, servo.get(table.PRESENT_POSITION))  # at power-up the goal is where it is
            # The servos refuse goals past the joints' ends, as a builder sets them to protect the arm.
            ends = sorted((joint.to_ticks(low), joint.to_ticks(high)))
            servo.set(table.MIN_POSITION_LIMIT, max(0, ends[0]))
            servo.set(table.MAX_POSITION_LIMIT, min(4095, ends[1]))
        self.bus = PtyBus(self.chain, self.lock)
        self.port_path = self.bus.port_path
        self._stop = threading.Event()
        self._frame: bytes | None = None
        self._frame_ready = threading.Condition()
        self.frames_served = 0
        self._threads: list[threading.Thread] = []
        self._server: http.server.ThreadingHTTPServer | None = None
        self.stream_url = ""

    # -- the world ---------------------------------------------------------------------------------
    @property
    def hung_up(self) -> bool:
        return self.bus.hung_up

    def _write_present(self) -> None:
        """The servos sense where the joints are and how fast they turn."""
        now = time.monotonic() - self._clock
        for servo, joint, q, qdot in zip(self.chain.bus, self.calibration.joints, self.sim.joint_positions(),
                                         self.sim.joint_velocities()):
            per_radian = joint.direction * joint.ticks_per_revolution / (2 * np.pi)
            servo.sense(joint.to_ticks(q), qdot * per_radian, now)

    def _targets(self, dt: float) -> np.ndarray:
        """Joint targets [rad] from the servos over the next `dt` [s]. A joint without torque stays
        where it was when torque went off, or where a hand last put it (a person holds it)."""
        targets = self.sim.joint_positions()
        for index, (servo, joint) in enumerate(zip(self.chain.bus, self.calibration.joints)):
            target = servo.target(dt)
            if target is not None:
                targets[index] = joint.to_angle(target)
                self._held[index] = np.nan
            else:
                if np.isnan(self._held[index]):
                    self._held[index] = targets[index]
                targets[index] = self._held[index]
        return targets

    def _hold_by_hand(self) -> None:
        """Joints without torque stay exactly where they are held: a hand is stiffer than the
        position actuators that stand in for it, which would let a joint sag or be pushed away
        between the hand's move and the bus's next read."""
        held = ~np.isnan(self._held)
        if held.any():
            self.sim.data.qpos[self.sim.qpos_index[held]] = self._held[held]
            self.sim.data.qvel[self.sim.dof_index[held]] = 0
            mujoco.mj_forward(self.sim.model, self.sim.data)

    def move_by_hand(self, q: np.ndarray) -> None:
        """Put the joints at q (3,) [rad], as a person moving the arm with torque off would."""
        with self.lock:
            self._held[:] = q
            self.sim.data.qpos[self.sim.qpos_index] = q
            self.sim.data.qvel[self.sim.dof_index] = 0  # the arm's: the task's objects move on
            self.sim.command(q)
            mujoco.mj_forward(self.sim.model, self.sim.data)
            self._write_present()

    def _limp(self) -> None:
        """Raise ConfigError unless every servo has its torque off (a servo holding its position
        cannot be turned by hand)."""
        held = [name for name, servo in zip(JOINT_NAMES, self.chain.bus) if servo.torque]
        if held:
            raise ConfigError(f"the {', '.join(held)} servo(s) hold their position (torque on): a hand cannot turn "
                              "them; turn torque off first (tasks.calibrate does)")

    def _move_by_hand_to(self, q: np.ndarray, speed: float, pause: float = 0.0) -> None:
        """Move the joints by hand from where they are to q (3,) [rad] in a straight line at
        `speed` [rad/s] for the joint that travels farthest, timed by the wall clock (as a hand
        moves, whatever the load), then hold them there for `pause` [s]."""
        with self.lock:
            start = self.sim.joint_positions().copy()
        seconds = float(np.max(np.abs(q - start))) / speed
        begin = time.monotonic()
        while (elapsed := time.monotonic() - begin) < seconds:
            self.move_by_hand(start + (q - start) * (elapsed / seconds))
            time.sleep(HAND_STEP_SECONDS)
        self.move_by_hand(q)
        time.sleep(pause)

    def sweep_by_hand(self, joint: str, speed: float = HAND_SPEED) -> tuple[float, float]:
        """Turn `joint` by hand through its whole range, as a person calibrating the arm does:
        the other joints out of the table's way first (folded as at home for base_yaw, upright
        for the others), then the joint to one end and the other, resting a moment at each, then
        the arm back where it was. Needs every servo's torque off (ConfigError otherwise).
        Returns the range (low, high) [rad] it went through (the model's)."""
        if joint not in JOINT_NAMES:
            raise ConfigError(f"unknown joint {joint!r}; joints: {', '.join(JOINT_NAMES)}")
        self._limp()
        index = JOINT_NAMES.index(joint)
        low, high = (float(end) for end in self.scene.model.jnt_range[self.sim.qpos_index[index]])
        with self.lock:
            start = self.sim.joint_positions().copy()
        clear = self.scene.home_q.copy() if index == 0 else np.zeros(len(JOINT_NAMES))
        clear[index] = start[index]
        self._move_by_hand_to(clear, speed)
        for angle, pause in ((low, HAND_PAUSE_SECONDS), (high, HAND_PAUSE_SECONDS), (start[index], 0.0)):
            q = clear.copy()
            q[index] = angle
            self._move_by_hand_to(q, speed, pause)
        self._move_by_hand_to(start, speed)
        return low, high

    def home_by_hand(self, speed: float = HAND_SPEED) -> None:
        """Put the arm in its home pose by hand (the model's `home` keyframe); needs every servo's
        torque off (ConfigError otherwise)."""
        self._limp()
        self._move_by_hand_to(self.scene.home_q.copy(), speed)

    def exact_pixels(self) -> tuple[np.ndarray, np.ndarray]:
        """Where the marker and the object project in the full frame now: (ee_px, object_px)."""
        with self.lock:
            camera = self.sim.camera
            return camera.project(self.sim.ee_position()), camera.project(self.sim.body_position(OBJECT_BODY))

    def _needs_putting_back(self) -> bool:
        """The task's episode is over (the puck pushed out), or the object lies within 2 cm of
        the workspace's edge where a camera could take it for out."""
        if self.task.terminated(self.sim):
            return True
        if not self.task.episodic_success:
            return False
        xy = self.sim.body_position(OBJECT_BODY)[:2]
        inner = self.workspace.half_extent - 0.02
        return bool(np.any(np.abs(xy - self.workspace.center) > inner))

    def _world_loop(self) -> None:
        try:
            self._simulate()
        finally:
            self.sim.close()  # its renderer belongs to this thread

    def _simulate(self) -> None:
        config = self.config
        last = time.perf_counter()
        next_frame = last
        timestep = self.scene.model.opt.timestep
        owed = 0.0  # wall time not yet simulated [s]
        out_since: float | None = None
        while not self._stop.is_set():
            time.sleep(config.physics_period)
            now = time.perf_counter()
            owed += min(now - last, 0.1)
            last = now
            steps = int(owed / timestep)
            if steps == 0:
                continue
            owed -= steps * timestep
            with self.lock:
                self.sim.command(self._targets(steps * timestep))
                self.task.before_physics(self.sim, steps * timestep)
                self.sim.advance(steps * timestep)
                self._hold_by_hand()
                self._write_present()
                if self._needs_putting_back():  # as a person would, a second after
                    out_since = out_since or now
                    if now - out_since > 1.0:
                        self.task.reset(self.sim, self.workspace, self.rng)
                        out_since = None
                else:
                    out_since = None
                frame = self.sim.full_frame() if now >= next_frame else None
            if frame is not None:
                next_frame = max(next_frame + 1.0 / config.fps, now)
                stream = io.BytesIO()
                PIL.Image.fromarray(frame).save(stream, format="JPEG", quality=config.jpeg_quality)
                with self._frame_ready:
                    self._frame = stream.getvalue()
                    self._frame_ready.notify_all()

    # -- the bus ------------------------------------------------------------------------------------
    def hang_up(self) -> None:
        """The port goes away, as an unplugged USB adapter would: the client's reads fail."""
        self.bus.hang_up()

    # -- the camera ---------------------------------------------------------------------------------
    def latest_jpeg(self, timeout: float = 2.0) -> bytes | None:
        with self._frame_ready:
            if self._frame is None:
                self._frame_ready.wait(timeout)
            return self._frame

    def _next_jpeg(self, previous: bytes | None) -> bytes | None:
        with self._frame_ready:
            self._frame_ready.wait_for(lambda: self._frame is not previous or self._stop.is_set(), timeout=2.0)
            return self._frame

    def _make_handler(self):
        emulator = self

        class Handler(http.server.BaseHTTPRequestHandler):
            def log_message(self, *args) -> None:
                pass

            def do_GET(self) -> None:
                if self.path.startswith("/frame.jpg"):
                    frame = emulator.latest_jpeg()
                    self.send_response(200)
                    self.send_header("Content-Type", "image/jpeg")
                    self.send_header("Content-Length", str(len(frame)))
                    self.end_headers()
                    self.wfile.write(frame)
                    return
                if not self.path.startswith("/stream.mjpg"):
                    self.send_error(404, "the stream is at /stream.mjpg, one frame at /frame.jpg")
                    return
                self.send_response(200)
                self.send_header("Content-Type", "multipart/x-mixed-replace; boundary=frame")
                self.send_header("Cache-Control", "no-cache")
                self.end_headers()
                frame = None
                try:
                    while not emulator._stop.is_set():
                        frame = emulator._next_jpeg(frame)
                        if frame is None:
                            continue
                        self.wfile.write(b"--frame\r\nContent-Type: image/jpeg\r\nContent-Length: "
                                         + str(len(frame)).encode() + b"\r\n\r\n" + frame + b"\r\n")
                        emulator.frames_served += 1
                except (BrokenPipeError, ConnectionResetError):
                    pass

        return Handler

    # -- running ------------------------------------------------------------------------------------
    def start(self) -> "ArmEmulator":
        self._server = http.server.ThreadingHTTPServer(("127.0.0.1", self.config.http_port), self._make_handler())
        self._server.daemon_threads = True
        self.stream_url = f"http://127.0.0.1:{self._server.server_address[1]}/stream.mjpg"
        self.bus.start()
        for target in (self._world_loop, self._server.serve_forever):
            thread = threading.Thread(target=target, daemon=True)
            thread.start()
            self._threads.append(thread)
        self.latest_jpeg()
        return self

    def stop(self) -> None:
        self._stop.set()
        with self._frame_ready:
            self._frame_ready.notify_all()
        if self._server is not None:
            self._server.shutdown()
            self._server.server_close()
        for thread in self._threads:
            thread.join(timeout=2.0)
        self.bus.stop()

    def __enter__(self) -> "ArmEmulator":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


__all__ = ["ArmEmulator", "EmulatorConfig", "HAND_SPEED"]
