"""Videos of an environment with the packages the lock already has (OpenCV's writer).

gymnasium's `RecordVideo` needs MoviePy (`gymnasium[other]`), which is not in the lock and wants an
older pillow than the lock's; this writes the same kind of file from `env.render()` frames.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from types import TracebackType

import numpy as np

from dcoach.errors import ConfigError

CODECS = {".mp4": "mp4v", ".avi": "MJPG"}
"""The file types written, by suffix, and their FourCC: both play in common players and browsers'
download viewers, and both read back with OpenCV."""


class VideoWriter:
    """Writes RGB uint8 frames (H, W, 3), all of one size, to an .mp4 or .avi file at `fps`.

    A context manager: the file is complete once it is closed."""

    def __init__(self, path: Path | str, fps: float):
        self.path = Path(path)
        if self.path.suffix not in CODECS:
            raise ConfigError(f"a video file must end in {' or '.join(CODECS)}, got {self.path}")
        if not self.path.parent.is_dir():
            raise ConfigError(f"the folder {self.path.parent} of {self.path} does not exist")
        if not fps > 0:
            raise ConfigError(f"a video's frame rate must be > 0, got {fps}")
        self.fps = float(fps)
        self.frames = 0
        self._writer = None  # opened at the first frame, whose size sets the video's
        self._size: tuple[int, int] | None = None

    def write(self, frame: np.ndarray) -> None:
        """Append one RGB frame, uint8 (H, W, 3)."""
        import cv2
        frame = np.asarray(frame)
        if frame.dtype != np.uint8 or frame.ndim != 3 or frame.shape[2] != 3:
            raise ConfigError(f"a video frame must be uint8 (H, W, 3), got {frame.dtype} {frame.shape}")
        size = (frame.shape[1], frame.shape[0])
        if self._writer is None:
            self._writer = cv2.VideoWriter(str(self.path), cv2.VideoWriter_fourcc(*CODECS[self.path.suffix]),
                                           self.fps, size)
            if not self._writer.isOpened():
                raise ConfigError(f"OpenCV cannot write {self.path}")
            self._size = size
        elif size != self._size:
            raise ConfigError(f"every frame of a video has the first one's size {self._size}, got {size}")
        self._writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))  # OpenCV stores BGR
        self.frames += 1

    def close(self) -> None:
        if self._writer is not None:
            self._writer.release()
            self._writer = None

    def __enter__(self) -> "VideoWriter":
        return self

    def __exit__(self, exc_type: type | None, exc: BaseException | None, traceback: TracebackType | None) -> None:
        self.close()


def record_video(env, path: Path | str, act: Callable[[np.ndarray], np.ndarray] | None = None, steps: int = 100,
                 seed: int | None = None) -> int:
    """Run `env` (made with render_mode='rgb_array') for `steps` steps, acting with `act(observation)`
    (None: random actions from the action space, seeded by `seed`), and write every rendered
    frame, the reset's first, to `path` at the env's `render_fps`. Returns the frames written."""
    if env.render_mode != "rgb_array":
        raise ConfigError("record_video needs an env made with render_mode='rgb_array', e.g. "
                          "gymnasium.make('dcoach/Reacher-v0', render_mode='rgb_array')")
    fps = (env.metadata or {}).get("render_fps") or 10
    observation, _ = env.reset(seed=seed)
    if act is None:
        env.action_space.seed(seed)
    with VideoWriter(path, fps) as video:
        video.write(env.render())
        for _ in range(steps):
            action = env.action_space.sample() if act is None else act(observation)
            observation, _, terminated, truncated, _ = env.step(action)
            video.write(env.render())
            if terminated or truncated:
                observation, _ = env.reset()
        return video.frames


def read_video(path: Path | str) -> np.ndarray:
    """Every frame of a video file as RGB uint8 (T, H, W, 3)."""
    import cv2
    capture = cv2.VideoCapture(str(path))
    frames = []
    try:
        while True:
            ok, frame = capture.read()
            if not ok:
                break
            frames.append(cv2.cvtColor(frame, cv2.COLOR_BGR2RGB))
    finally:
        capture.release()
    if not frames:
        raise ConfigError(f"{path} holds no frames that OpenCV can read")
    return np.stack(frames)


__all__ = ["VideoWriter", "read_video", "record_video"]
