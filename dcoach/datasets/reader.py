"""Read a LeRobotDataset v3.0 folder into numpy arrays: every frame's features, its episodes, and
its images (decoded from its videos, or from the PNG bytes of an `image` feature)."""

from __future__ import annotations

import io
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dcoach.datasets import layout
from dcoach.datasets.video import read_video
from dcoach.errors import DatasetError


@dataclass
class LeRobotFrames:
    """A whole dataset in memory, one row per frame in `index` order."""

    directory: Path
    info: dict[str, Any]
    columns: dict[str, np.ndarray]
    """Per feature that is not an image: (N,) for shape [1], (N, n) for a vector."""
    image_keys: tuple[str, ...]
    """The features that are images (dtype video or image)."""
    episode_lengths: list[int]
    tasks: list[str]
    """Task strings by task_index."""
    metadata: dict[str, Any] | None
    """This testbed's meta/dcoach.json (None: a dataset it did not write)."""

    @property
    def fps(self) -> float:
        return float(self.info["fps"])

    @property
    def frames(self) -> int:
        return int(sum(self.episode_lengths))

    def feature(self, name: str) -> dict[str, Any]:
        return self.info["features"][name]

    def images(self, key: str) -> np.ndarray:
        """The frames of image feature `key` (N, H, W, C) uint8, in index order."""
        if key not in self.image_keys:
            raise DatasetError(f"{self.directory} has no image feature {key!r}; its images: "
                               f"{', '.join(self.image_keys) or 'none'}")
        feature = self.feature(key)
        if feature["dtype"] == "image":
            return _png_frames(self.directory, key)
        return _video_frames(self, key)


def _png_frames(directory: Path, key: str) -> np.ndarray:
    import pyarrow.parquet as pq
    from PIL import Image
    frames = []
    for path in sorted((directory / "data").glob("*/*.parquet")):
        for cell in pq.read_table(path, columns=[key]).column(key).to_pylist():
            frames.append(np.asarray(Image.open(io.BytesIO(cell["bytes"])).convert("RGB")))
    return np.stack(frames)


def _episodes_table(directory: Path) -> dict[str, list]:
    import pyarrow.parquet as pq
    paths = sorted((directory / layout.EPISODES_DIR).glob("*/*.parquet"))
    if not paths:
        raise DatasetError(f"{directory} is not a LeRobot v3 dataset: no {layout.EPISODES_DIR}/chunk-*/file-*.parquet")
    rows: dict[str, list] = {}
    for path in paths:
        table = pq.read_table(path)
        for name in table.column_names:
            if not name.startswith("stats/"):
                rows.setdefault(name, []).extend(table.column(name).to_pylist())
    order = np.argsort(rows["episode_index"])
    return {name: [values[i] for i in order] for name, values in rows.items()}


def _video_frames(frames: LeRobotFrames, key: str) -> np.ndarray:
    """Each episode's span of its video file (from_timestamp to to_timestamp), episodes in order."""
    episodes = _episodes_table(frames.directory)
    decoded: dict[Path, np.ndarray] = {}
    pieces = []
    for episode, length in enumerate(frames.episode_lengths):
        path = frames.directory / frames.info["video_path"].format(
            video_key=key, chunk_index=episodes[f"videos/{key}/chunk_index"][episode],
            file_index=episodes[f"videos/{key}/file_index"][episode])
        if path not in decoded:
            if not path.is_file():
                raise DatasetError(f"{frames.directory}: the video of {key} for episode {episode} ({path}) is missing")
            decoded[path] = read_video(path)
        start = round(float(episodes[f"videos/{key}/from_timestamp"][episode]) * frames.fps)
        piece = decoded[path][start:start + length]
        if len(piece) != length:
            raise DatasetError(f"{path}: episode {episode} needs frames {start}-{start + length - 1} of {key}, "
                               f"the video has {len(decoded[path])}")
        pieces.append(piece)
    return np.concatenate(pieces)


def _task_strings(directory: Path) -> list[str]:
    import pyarrow.parquet as pq
    path = directory / layout.TASKS_PATH
    if not path.is_file():
        return []
    table = pq.read_table(path)
    names = "task" if "task" in table.column_names else "__index_level_0__"
    if names not in table.column_names:
        return []
    by_index = dict(zip(table.column("task_index").to_pylist(), table.column(names).to_pylist()))
    return [by_index[index] for index in sorted(by_index)]


def is_dataset(directory: Path) -> bool:
    """Whether `directory` holds a LeRobot dataset (its meta/info.json)."""
    return (Path(directory) / layout.INFO_PATH).is_file()


def read_dataset(directory: str | Path) -> LeRobotFrames:
    """Read the dataset in `directory` (DatasetError if it is not a LeRobot v3.0 dataset)."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    directory = Path(directory)
    info_path = directory / layout.INFO_PATH
    if not info_path.is_file():
        raise DatasetError(f"{directory} holds no LeRobot dataset (no {layout.INFO_PATH})")
    try:
        info = json.loads(info_path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise DatasetError(f"{info_path} is corrupt: {error}") from None
    version = info.get("codebase_version")
    if version != layout.CODEBASE_VERSION:
        raise DatasetError(f"{directory} is a LeRobot dataset of format {version}; this testbed reads "
                           f"{layout.CODEBASE_VERSION} (LeRobot converts v2.1 datasets with its "
                           "convert_dataset_v21_to_v30 script)")
    features = info.get("features", {})
    image_keys = tuple(name for name, feature in features.items() if feature.get("dtype") in ("video", "image"))
    paths = sorted((directory / "data").glob("*/*.parquet"))
    if not paths:
        raise DatasetError(f"{directory} has no frames (no data/chunk-*/file-*.parquet)")
    wanted = [name for name, feature in features.items() if feature.get("dtype") not in ("video", "image", "string")]
    table = pa.concat_tables([pq.read_table(path, columns=[name for name in wanted
                                                           if name in pq.read_schema(path).names])
                              for path in paths])
    columns: dict[str, np.ndarray] = {}
    for name in table.column_names:
        column = table.column(name).combine_chunks()
        if pa.types.is_list(column.type) or pa.types.is_fixed_size_list(column.type) \
                or pa.types.is_large_list(column.type):
            columns[name] = np.asarray(column.to_pylist(), dtype=features[name]["dtype"])
        else:
            columns[name] = column.to_numpy(zero_copy_only=False)
    if "index" in columns:
        order = np.argsort(columns["index"], kind="stable")
        columns = {name: values[order] for name, values in columns.items()}
    episodes = _episodes_table(directory)
    metadata_path = directory / layout.DCOACH_PATH
    metadata = json.loads(metadata_path.read_text()) if metadata_path.is_file() else None
    return LeRobotFrames(directory=directory, info=info, columns=columns, image_keys=image_keys,
                         episode_lengths=[int(length) for length in episodes["length"]],
                         tasks=_task_strings(directory), metadata=metadata)
