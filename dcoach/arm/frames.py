"""Camera frames from OpenCV: a device index, a device path, a video file or a stream URL.

A reader thread keeps only the newest frame, so that taking one never waits for the camera
(and a live camera's buffer never serves stale frames).
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import cv2
import numpy as np

from dcoach.errors import DeviceError


def open_capture(source: str) -> cv2.VideoCapture:
    """`source`: '0' (a device index), '/dev/video0', 'file.mp4' or 'http://host:port/stream.mjpg'."""
    capture = cv2.VideoCapture(int(source)) if source.isdigit() else cv2.VideoCapture(source)
    if not capture.isOpened():
        raise DeviceError(f"cannot open the camera {source!r}: give a device index (0), a device path, "
                          "a video file or a stream URL")
    return capture


class FrameSource:
    """The newest RGB frame (H, W, 3) uint8 of a camera, read on a background thread."""

    def __init__(self, source: str, timeout: float = 5.0):
        self.source = source
        self.timeout = timeout
        self.capture = open_capture(source)
        self._frame: np.ndarray | None = None
        self._frame_time = 0.0
        self._count = 0
        self.reconnects = 0
        """Times the stream or device dropped out and was opened again."""
        self._failed: str | None = None
        self._lock = threading.Condition()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._read_loop, name="camera", daemon=True)
        self._thread.start()
        self.latest()  # the first frame, or a clear error

    def _read_loop(self) -> None:
        while not self._stop.is_set():
            ok, bgr = self.capture.read()
            if not ok:
                if self._reopen():
                    continue
                with self._lock:
                    self._failed = f"the camera {self.source!r} stopped giving frames"
                    self._lock.notify_all()
                return
            rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
            with self._lock:
                self._frame, self._frame_time = rgb, time.monotonic()
                self._count += 1
                self._lock.notify_all()

    def _reopen(self, attempts: int = 5) -> bool:
        """A stream or a device that dropped out is opened again (a video file that ended is not)."""
        if Path(self.source).is_file():
            return False
        for _ in range(attempts):
            if self._stop.wait(0.2):
                return False
            self.capture.release()
            try:
                self.capture = open_capture(self.source)
            except DeviceError:
                continue
            self.reconnects += 1
            return True
        return False

    @property
    def frames_read(self) -> int:
        return self._count

    def latest(self) -> np.ndarray:
        """The newest frame (waits for the first one up to `timeout`)."""
        with self._lock:
            if self._frame is None:
                self._lock.wait_for(lambda: self._frame is not None or self._failed is not None, self.timeout)
            if self._frame is None:
                raise DeviceError(self._failed or f"no frame from the camera {self.source!r} in {self.timeout:g} s")
            if time.monotonic() - self._frame_time > self.timeout:
                raise DeviceError(self._failed or f"no new frame from the camera {self.source!r} for "
                                  f"{self.timeout:g} s")
            return self._frame

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        self.capture.release()
