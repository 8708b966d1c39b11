"""Teaching sessions as LeRobotDataset v3.0 folders, and such datasets read back (written with
pyarrow and PyAV: the project's `datasets` extra).

`export_session` writes a session folder as a dataset; `read_dataset` reads any v3.0 dataset into
arrays; `dataset_corrections` turns one into what a learner is fed (`tasks.replay DATASET`).
"""

from dcoach.datasets.corrections import DatasetCorrections, dataset_corrections
from dcoach.datasets.reader import LeRobotFrames, is_dataset, read_dataset
from dcoach.datasets.session_export import export_session
from dcoach.datasets.writer import Column, write_dataset

__all__ = ["Column", "DatasetCorrections", "LeRobotFrames", "dataset_corrections", "export_session", "is_dataset",
           "read_dataset", "write_dataset"]
