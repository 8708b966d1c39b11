"""Write a LeRobotDataset v3.0 folder from whole columns (`dcoach.datasets.layout` has the layout).

All episodes go to one data file and one video file per image key: a teaching session is far
below LeRobot's file size limits (a 10-minute reacher session is about 1 MB of parquet).
"""

from __future__ import annotations

import json
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dcoach.datasets import layout
from dcoach.datasets.video import video_info, write_video
from dcoach.errors import DatasetError


@dataclass(frozen=True)
class Column:
    """One per-frame feature of the dataset: `values` (N, *shape) of numpy dtype float32, int64 or bool."""

    values: np.ndarray
    names: Sequence[str] | None = None
    """The names of its entries (LeRobot's "names"), e.g. the action's dimensions."""


def _dtype_name(values: np.ndarray) -> str:
    if values.dtype == np.bool_:
        return "bool"
    if values.dtype in (np.float32, np.int64):
        return str(values.dtype)
    raise DatasetError(f"a dataset column must be float32, int64 or bool, got {values.dtype}")


def _arrow_column(values: np.ndarray) -> Any:
    import pyarrow as pa
    if values.ndim == 1:
        return pa.array(values)
    if values.ndim == 2:
        return pa.FixedSizeListArray.from_arrays(pa.array(values.reshape(-1)), values.shape[1])
    raise DatasetError(f"a dataset column holds scalars or vectors per frame, got shape {values.shape[1:]}")


def _image_stats(frames: np.ndarray) -> dict[str, np.ndarray]:
    """Per channel of (N, H, W, C) uint8 frames, in [0, 1]: exact, from each channel's histogram."""
    levels = np.arange(256, dtype=np.float64) / 255.0
    counts = np.stack([np.bincount(frames[..., channel].ravel(), minlength=256)
                       for channel in range(frames.shape[3])]).astype(np.float64)  # (C, 256)
    total = counts.sum(axis=1)
    mean = counts @ levels / total
    stats = {"min": np.array([levels[np.flatnonzero(row)[0]] for row in counts]),
             "max": np.array([levels[np.flatnonzero(row)[-1]] for row in counts]),
             "mean": mean, "std": np.sqrt(counts @ levels ** 2 / total - mean ** 2)}
    cumulative = np.cumsum(counts, axis=1) / total[:, None]
    for quantile in layout.QUANTILES:
        stats[f"q{round(quantile * 100):02d}"] = np.array([levels[np.searchsorted(row, quantile)] for row in cumulative])
    return stats


def feature_stats(values: np.ndarray, image: bool = False) -> dict[str, list]:
    """LeRobot's stats of one feature: min, max, mean, std, count and the QUANTILES (q01 ... q99),
    per entry of a vector (NaN entries ignored), per channel of images (N, H, W, C) uint8 scaled to
    [0, 1] (each as (C, 1, 1); a quantile is the lowest level at or above that share of the pixels)."""
    if image:
        stats = _image_stats(values)
    else:
        data = values.astype(np.float64).reshape(len(values), -1)
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # an all-NaN entry (no policy action in a demonstration)
            stats = {"min": np.nanmin(data, axis=0), "max": np.nanmax(data, axis=0),
                     "mean": np.nanmean(data, axis=0), "std": np.nanstd(data, axis=0)}
            for quantile in layout.QUANTILES:
                stats[f"q{round(quantile * 100):02d}"] = np.nanquantile(data, quantile, axis=0)
    shaped = {name: (value.reshape(-1, 1, 1) if image else value).tolist() for name, value in stats.items()}
    shaped["count"] = [int(len(values))]
    return shaped


def _tasks_table(task: str) -> Any:
    """meta/tasks.parquet as pandas writes it (the task string is the frame's index), without pandas."""
    import pyarrow as pa
    pandas_metadata = {"index_columns": ["__index_level_0__"],
                       "column_indexes": [{"name": None, "field_name": None, "pandas_type": "unicode",
                                           "numpy_type": "object", "metadata": {"encoding": "UTF-8"}}],
                       "columns": [{"name": "task_index", "field_name": "task_index", "pandas_type": "int64",
                                    "numpy_type": "int64", "metadata": None},
                                   {"name": None, "field_name": "__index_level_0__", "pandas_type": "unicode",
                                    "numpy_type": "object", "metadata": None}],
                       # LeRobot reads the file with pandas (3.1 in the loader test); the version named is a label
                       "creator": {"library": "pyarrow", "version": pa.__version__}, "pandas_version": "2.2.0"}
    table = pa.table({"task_index": pa.array([0], pa.int64()), "__index_level_0__": pa.array([task], pa.string())})
    return table.replace_schema_metadata({b"pandas": json.dumps(pandas_metadata).encode()})


def write_dataset(directory: Path, *, fps: float, episode_lengths: Sequence[int], task: str,
                  columns: Mapping[str, Column], images: Mapping[str, np.ndarray], robot_type: str | None = None,
                  codec: str = "lossless", extra_metadata: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Write the dataset: episodes of `episode_lengths` frames, one after another, all of `task`.

    columns: name -> Column of N = sum(episode_lengths) rows; images: video key
    (`observation.images.<camera>`) -> (N, H, W, C) uint8 frames; extra_metadata: written to
    meta/dcoach.json. Returns the info.json written."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    directory = Path(directory)
    lengths = np.asarray(episode_lengths, dtype=np.int64)
    total = int(lengths.sum())
    for name, column in columns.items():
        if len(column.values) != total:
            raise DatasetError(f"column {name} has {len(column.values)} rows for {total} frames")
    for key, frames in images.items():
        if frames.shape[0] != total or frames.ndim != 4 or frames.dtype != np.uint8:
            raise DatasetError(f"{key}: frames must be (N={total}, H, W, C) uint8, got {frames.shape} {frames.dtype}")
    episode_index = np.repeat(np.arange(len(lengths), dtype=np.int64), lengths)
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(np.int64)
    frame_index = np.arange(total, dtype=np.int64) - np.repeat(starts, lengths)
    index_columns = {"timestamp": (frame_index / fps).astype(np.float32), "frame_index": frame_index,
                     "episode_index": episode_index, "index": np.arange(total, dtype=np.int64),
                     "task_index": np.zeros(total, dtype=np.int64)}

    features: dict[str, dict] = {}
    for key, frames in images.items():
        features[key] = {"dtype": "video", "shape": [int(frames.shape[1]), int(frames.shape[2]), 3],
                         "names": ["height", "width", "channels"]}
    for name, column in columns.items():
        values = column.values
        features[name] = {"dtype": _dtype_name(values), "shape": [1] if values.ndim == 1 else [int(values.shape[1])],
                          "names": list(column.names) if column.names is not None else None}
    features.update(layout.INDEX_FEATURES)

    data_path = directory / layout.DATA_PATH.format(chunk_index=0, file_index=0)
    data_path.parent.mkdir(parents=True, exist_ok=True)
    table = pa.table({name: _arrow_column(column.values) for name, column in columns.items()}
                     | {name: pa.array(values) for name, values in index_columns.items()})
    pq.write_table(table, data_path, compression="snappy")

    for key, frames in images.items():
        path = directory / layout.VIDEO_PATH.format(video_key=key, chunk_index=0, file_index=0)
        write_video(path, frames, fps, codec)
        features[key]["info"] = video_info(path)

    all_values = {name: column.values for name, column in columns.items()} | index_columns
    stats = {name: feature_stats(values) for name, values in all_values.items()}
    stats |= {key: feature_stats(frames, image=True) for key, frames in images.items()}
    episode_rows: dict[str, list] = {"episode_index": list(range(len(lengths))), "tasks": [[task]] * len(lengths),
                                     "length": lengths.tolist(), "data/chunk_index": [0] * len(lengths),
                                     "data/file_index": [0] * len(lengths), "dataset_from_index": starts.tolist(),
                                     "dataset_to_index": (starts + lengths).tolist()}
    for key in images:
        episode_rows[f"videos/{key}/chunk_index"] = [0] * len(lengths)
        episode_rows[f"videos/{key}/file_index"] = [0] * len(lengths)
        episode_rows[f"videos/{key}/from_timestamp"] = (starts / fps).tolist()
        episode_rows[f"videos/{key}/to_timestamp"] = ((starts + lengths) / fps).tolist()
    episode_rows["meta/episodes/chunk_index"] = [0] * len(lengths)
    episode_rows["meta/episodes/file_index"] = [0] * len(lengths)
    episode_stats: dict[str, list] = {}
    for episode, (start, length) in enumerate(zip(starts, lengths)):
        rows = slice(int(start), int(start + length))
        one = {name: feature_stats(values[rows]) for name, values in all_values.items()}
        one |= {key: feature_stats(frames[rows], image=True) for key, frames in images.items()}
        for name, feature in one.items():
            for stat, value in feature.items():
                episode_stats.setdefault(f"stats/{name}/{stat}", []).append(value)
    episodes_path = directory / layout.EPISODES_PATH.format(chunk_index=0, file_index=0)
    episodes_path.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.table(episode_rows | episode_stats), episodes_path)
    pq.write_table(_tasks_table(task), directory / layout.TASKS_PATH)

    integral_fps = float(fps).is_integer()
    info = {"codebase_version": layout.CODEBASE_VERSION, "robot_type": robot_type,
            "total_episodes": len(lengths), "total_frames": total, "total_tasks": 1,
            "chunks_size": layout.CHUNKS_SIZE, "data_files_size_in_mb": layout.DATA_FILE_MB,
            "video_files_size_in_mb": layout.VIDEO_FILE_MB, "fps": int(fps) if integral_fps else float(fps),
            "splits": {"train": f"0:{len(lengths)}"}, "data_path": layout.DATA_PATH,
            "video_path": layout.VIDEO_PATH if images else None, "features": features}
    (directory / layout.INFO_PATH).write_text(json.dumps(info, indent=4))
    (directory / layout.STATS_PATH).write_text(json.dumps(stats, indent=4))
    if extra_metadata is not None:
        (directory / layout.DCOACH_PATH).write_text(json.dumps(dict(extra_metadata), indent=2))
    return info
