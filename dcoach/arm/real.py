"""The real arm as an ArmEnv backend: Dynamixel servos for the joints, a camera for the frames,
colour detection for where the marker and the object are.

It offers what the env and the tasks use of the simulation backend: joint readings, joint
targets, time passing (in real time, to the control period), the camera's frames, and the
positions of the end effector and the object, here estimated from the image (pixels found by
colour, cast onto their known heights over the table through the scene's camera model).
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from dcoach.arm.calibration import Calibration
from dcoach.arm.camera import PinholeCamera
from dcoach.arm.dynamixel.driver import DynamixelArm
from dcoach.arm.frames import FrameSource
from dcoach.arm.image import resize_area
from dcoach.arm.model import ARM_PREFIX, CAMERA_NAME, EE_SITE, JOINT_NAMES, OBJECT_BODY, ArmScene
from dcoach.arm.vision import find_colour
from dcoach.pacing import Pacer


def visible_top(model: mujoco.MjModel, data: mujoco.MjData, body: str) -> float:
    """World z [m] of the highest face of `body`'s geoms (upright), at the model's initial pose."""
    body_id = model.body(body).id
    tops = [data.geom_xpos[g][2] + model.geom_aabb[g][5] for g in range(model.ngeom) if model.geom_bodyid[g] == body_id]
    return float(max(tops))


class RealBackend:
    """Servos on `port` and the camera `camera_source`, for the arm of `scene`."""

    simulated = False

    def __init__(self, scene: ArmScene, calibration: Calibration, ee_height: float, camera_source: str,
                 port: str | None = None):
        self.scene = scene
        self.calibration = calibration
        self.ee_height = ee_height
        self.camera_frames = FrameSource(camera_source)
        try:
            self.arm = DynamixelArm(calibration, port)
        except Exception:
            self.camera_frames.close()
            raise
        # A mirror of the scene with the measured joints, for what needs a model (viewers, 3D).
        self.model = scene.model
        self.data = mujoco.MjData(self.model)
        mujoco.mj_forward(self.model, self.data)
        self.qpos_index = np.array([self.model.joint(ARM_PREFIX + n).qposadr[0] for n in JOINT_NAMES])
        self.object_height = visible_top(self.model, self.data, OBJECT_BODY)
        """The camera sees the object's top face: its centre is what the colour blob's centre shows."""
        frame = self.camera_frames.latest()
        self.camera = PinholeCamera.from_model(self.model, self.data, CAMERA_NAME, width=frame.shape[1],
                                               height=frame.shape[0])
        self._q = self.arm.read_positions()
        self._frame = frame
        self._ee_px = self.camera.project(self.data.site(ARM_PREFIX + EE_SITE).xpos)
        self._object_px = np.array([0.5 * frame.shape[1], 0.5 * frame.shape[0]])
        self.pacer: Pacer | None = None
        """Holds the steps to the control period (made at the first step, with its duration)."""
        self.io_seconds: list[float] = []
        """Per control step: wall time of the sync write, the sync read and the frame grab [s]."""
        self.missed = {"marker": 0, "object": 0}
        self._write_seconds = 0.0
        self._locate()

    # -- the arm --------------------------------------------------------------------------------------
    def reset(self, q: np.ndarray) -> None:
        """Bring the arm to q (3,) [rad] (the world itself is not reset: the object is where it is)."""
        self._q = self.arm.wait_until_reached(q, timeout=self.calibration.settle_seconds)
        if self.pacer is not None:
            self.pacer.restart()  # the time the arm took to get home is no lateness
        self.sense()

    def joint_positions(self) -> np.ndarray:
        return self._q.copy()

    def command(self, q: np.ndarray) -> None:
        start = time.perf_counter()
        self.arm.write_goal(q)
        self._write_seconds = time.perf_counter() - start

    def advance(self, duration: float) -> None:
        """Let `duration` [s] pass since the last step (the world moves by itself), then read the
        joints and take the newest frame."""
        if self.pacer is None or self.pacer.period != duration:
            self.pacer = Pacer(duration)
        self.pacer.wait()
        start = time.perf_counter()
        self.sense()
        self.io_seconds.append(self._write_seconds + time.perf_counter() - start)

    def sense(self) -> None:
        """Read the joints and take the newest frame (and find the marker and the object in it)."""
        self._q = self.arm.read_positions()
        self._frame = self.camera_frames.latest()
        self.data.qpos[self.qpos_index] = self._q
        mujoco.mj_kinematics(self.model, self.data)
        self._locate()

    def _locate(self) -> None:
        marker = find_colour(self._frame, self.calibration.marker_colour)
        found = find_colour(self._frame, self.calibration.object_colour)
        if marker is None:
            self.missed["marker"] += 1  # hidden: keep where it was last seen
        else:
            self._ee_px = marker
        if found is None:
            self.missed["object"] += 1
        else:
            self._object_px = found

    # -- what the env and tasks read ------------------------------------------------------------------
    def ee_px(self) -> np.ndarray:
        return self._ee_px.copy()

    def object_px(self) -> np.ndarray:
        return self._object_px.copy()

    def ee_position(self) -> np.ndarray:
        """The marker's world position (3,) [m], from the image at the task's end-effector height."""
        return self.camera.unproject(self._ee_px, self.ee_height)

    def body_position(self, name: str) -> np.ndarray:
        if name != OBJECT_BODY:
            raise KeyError(f"on the real arm only the {OBJECT_BODY!r} is seen, not {name!r}")
        return self.camera.unproject(self._object_px, self.object_height)

    def observation(self, height: int, width: int) -> np.ndarray:
        return resize_area(self._frame, height, width)

    def full_frame(self) -> np.ndarray:
        return self._frame

    def forward(self) -> None:
        """Nothing to recompute: the real world's positions are what the camera sees."""

    def report(self) -> dict:
        """Device figures for the session summary: bus faults, detection misses, step I/O times."""
        io_ms = 1e3 * np.asarray(self.io_seconds) if self.io_seconds else np.zeros(1)
        return {**self.arm.counters.as_dict(), "marker_missed": self.missed["marker"],
                "object_missed": self.missed["object"], "io_ms_p50": float(np.percentile(io_ms, 50)),
                "io_ms_p99": float(np.percentile(io_ms, 99)), "frames_read": self.camera_frames.frames_read,
                "camera_reconnects": self.camera_frames.reconnects}

    @property
    def paces_itself(self) -> bool:
        return True

    def close(self) -> None:
        try:
            self.arm.close()
        finally:
            self.camera_frames.close()
