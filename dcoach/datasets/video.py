"""Frames to an mp4 file and back, with PyAV (imported when first used: the `datasets` extra).

Two codecs: `lossless` (H.264 in RGB, libx264rgb at qp 0: every pixel comes back as it was
written, so a policy trained from the file learns what it would have learnt from the frames) and
`av1` (SVT-AV1 in yuv420p at crf 30 with a key frame every 2 frames, as LeRobot writes its
datasets: smaller, and the colours come back only approximately).
"""

from __future__ import annotations

from collections.abc import Iterable
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from dcoach.errors import DatasetError

CODECS: dict[str, tuple[str, str, dict[str, str]]] = {
    "lossless": ("libx264rgb", "rgb24", {"qp": "0", "preset": "veryfast"}),
    "av1": ("libsvtav1", "yuv420p", {"crf": "30", "g": "2", "preset": "8"}),
}
"""Codec name -> (PyAV encoder, pixel format, encoder options)."""


def _av() -> Any:
    try:
        import av
    except ImportError:
        raise DatasetError("writing or reading a dataset's videos needs PyAV: pip install av (the project's "
                           "'datasets' extra; `make` installs it from requirements.lock)") from None
    return av


def write_video(path: Path, frames: Iterable[np.ndarray], fps: float, codec: str = "lossless") -> int:
    """Encode `frames` (H, W, 3) uint8 RGB into the mp4 file `path`, frame i at time i / fps [s]
    (a grey frame (H, W, 1) is written as RGB). Returns the number of frames written."""
    if codec not in CODECS:
        raise DatasetError(f"unknown video codec {codec!r}: one of {', '.join(CODECS)}")
    av = _av()
    encoder, pix_fmt, options = CODECS[codec]
    path.parent.mkdir(parents=True, exist_ok=True)
    count = 0
    with av.open(str(path), mode="w") as container:
        stream = None
        for frame in frames:
            frame = np.ascontiguousarray(np.broadcast_to(frame, (*frame.shape[:2], 3)), dtype=np.uint8)
            if stream is None:
                stream = container.add_stream(encoder, rate=Fraction(fps).limit_denominator(1000))
                stream.width, stream.height = frame.shape[1], frame.shape[0]
                stream.pix_fmt = pix_fmt
                stream.options = options
            picture = av.VideoFrame.from_ndarray(frame, format="rgb24")
            picture.pts = count
            for packet in stream.encode(picture):
                container.mux(packet)
            count += 1
        if stream is not None:
            for packet in stream.encode():
                container.mux(packet)
    return count


def read_video(path: Path, start: int = 0, stop: int | None = None) -> np.ndarray:
    """The frames [start, stop) of the mp4 file `path` as (n, H, W, 3) uint8 RGB, in order."""
    av = _av()
    frames = []
    try:
        with av.open(str(path)) as container:
            for index, frame in enumerate(container.decode(video=0)):
                if stop is not None and index >= stop:
                    break
                if index >= start:
                    frames.append(frame.to_ndarray(format="rgb24"))
    except (OSError, av.error.FFmpegError) as error:
        raise DatasetError(f"{path}: cannot read the video: {error}") from None
    if not frames:
        return np.zeros((0, 0, 0, 3), dtype=np.uint8)
    return np.stack(frames)


def video_info(path: Path) -> dict[str, Any]:
    """The stream's facts as LeRobot's info.json keeps them under a video feature's "info"."""
    av = _av()
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        return {"video.height": stream.height, "video.width": stream.width,
                "video.codec": stream.codec_context.codec.canonical_name,
                "video.pix_fmt": stream.pix_fmt, "video.is_depth_map": False,
                "video.fps": float(stream.base_rate) if stream.base_rate is not None else None,
                "video.channels": 3, "has_audio": False}
