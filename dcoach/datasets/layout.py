"""The folder layout of a LeRobotDataset v3.0, as LeRobot's own loader reads it.

    meta/info.json                                  codebase_version "v3.0", fps, features, path templates
    meta/stats.json                                 per feature: min, max, mean, std, count, q01 ... q99
    meta/tasks.parquet                              task string (the index) -> task_index
    meta/episodes/chunk-000/file-000.parquet        one row per episode: its length, its rows in the
                                                    data file, its span in each video, its stats
    data/chunk-000/file-000.parquet                 one row per frame (many episodes share a file)
    videos/<key>/chunk-000/file-000.mp4             one video per image key, the episodes one after another

Every frame has `timestamp` (float32, [s] from its episode's start), `frame_index` (within its
episode), `episode_index`, `index` (within the dataset) and `task_index` (int64).
"""

from __future__ import annotations

CODEBASE_VERSION = "v3.0"
INFO_PATH = "meta/info.json"
STATS_PATH = "meta/stats.json"
TASKS_PATH = "meta/tasks.parquet"
EPISODES_DIR = "meta/episodes"
CHUNK_FILE = "chunk-{chunk_index:03d}/file-{file_index:03d}"
EPISODES_PATH = EPISODES_DIR + "/" + CHUNK_FILE + ".parquet"
DATA_PATH = "data/" + CHUNK_FILE + ".parquet"
VIDEO_PATH = "videos/{video_key}/" + CHUNK_FILE + ".mp4"
CHUNKS_SIZE = 1000
"""Files per chunk folder (LeRobot's default)."""
DATA_FILE_MB = 100
VIDEO_FILE_MB = 200
"""LeRobot's size limits of one data or video file [MB]: it starts a new file beyond them."""

INDEX_FEATURES: dict[str, dict] = {
    "timestamp": {"dtype": "float32", "shape": [1], "names": None},
    "frame_index": {"dtype": "int64", "shape": [1], "names": None},
    "episode_index": {"dtype": "int64", "shape": [1], "names": None},
    "index": {"dtype": "int64", "shape": [1], "names": None},
    "task_index": {"dtype": "int64", "shape": [1], "names": None},
}
"""The features every LeRobot dataset has, whatever it records."""

QUANTILES = (0.01, 0.10, 0.50, 0.90, 0.99)
"""The quantiles stats.json keeps (as q01, q10, q50, q90, q99)."""

DCOACH_PATH = "meta/dcoach.json"
"""This testbed's own metadata of a dataset it exported: the session's task, variant, seeds,
settings and agent steps (other tools ignore the file)."""
