"""Read a dataset with LeRobot's own loader and write what it gives as arrays (for tests/test_datasets.py).

    PYTHON lerobot_loader.py DATASET_DIR OUT.npz

Run by a Python of a separate environment that has LeRobot's loader: the standalone
`lerobot-dataset` package (0.4.4, module `ledataset`) or `lerobot`; its path is given to the
tests in DCOACH_LEROBOT_PYTHON. The loader's pyav backend decodes through
torchvision.io.VideoReader; where torchvision cannot be imported (its PyPI wheels for torch
2.13.0 link CUDA libraries that the CPU build lacks), a stand-in module gives the loader the
names it imports and a VideoReader made with PyAV, and nothing else of torchvision is used.
"""

from __future__ import annotations

import importlib.machinery
import sys
import types

import numpy as np


def _stand_in_torchvision() -> None:
    import av
    import torch

    class VideoReader:
        """torchvision.io.VideoReader's surface that LeRobot's pyav backend uses."""

        def __init__(self, path: str, stream: str = "video"):
            self.container = av.open(path)
            self.stream = self.container.streams.video[0]
            self._start = 0.0

        def seek(self, seconds: float, keyframes_only: bool = False) -> None:
            self._start = seconds
            self.container.seek(int(seconds / self.stream.time_base), stream=self.stream, backward=True,
                                any_frame=not keyframes_only)

        def __iter__(self):
            for frame in self.container.decode(self.stream):
                image = torch.from_numpy(frame.to_ndarray(format="rgb24")).permute(2, 0, 1)
                yield {"data": image, "pts": float(frame.pts * self.stream.time_base)}

    class Unused:
        def __init__(self, *args, **kwargs):
            raise RuntimeError("torchvision stand-in: not available here")

    modules = {name: types.ModuleType(name) for name in
               ("torchvision", "torchvision.io", "torchvision.transforms", "torchvision.transforms.v2",
                "torchvision.transforms.v2.functional")}
    for name, module in modules.items():
        module.__spec__ = importlib.machinery.ModuleSpec(name, None)
    modules["torchvision"].io = modules["torchvision.io"]
    modules["torchvision"].transforms = modules["torchvision.transforms"]
    modules["torchvision"].set_video_backend = lambda backend: None
    modules["torchvision.io"].VideoReader = VideoReader
    modules["torchvision.transforms"].v2 = modules["torchvision.transforms.v2"]
    modules["torchvision.transforms.v2"].functional = modules["torchvision.transforms.v2.functional"]
    for name in ("Transform", "Compose", "ColorJitter", "RandomAffine", "Resize", "ToTensor", "Normalize",
                 "RandomResizedCrop", "RandomCrop", "CenterCrop"):
        setattr(modules["torchvision.transforms"], name, Unused)
        setattr(modules["torchvision.transforms.v2"], name, Unused)
    sys.modules.update(modules)


def main(directory: str, out: str) -> None:
    try:
        import torchvision  # noqa: F401
    except (ImportError, RuntimeError, OSError):
        for name in [name for name in sys.modules if name.startswith("torchvision")]:
            del sys.modules[name]
        _stand_in_torchvision()
    try:
        from ledataset.datasets.lerobot_dataset import LeRobotDataset
    except ImportError:
        from lerobot.datasets.lerobot_dataset import LeRobotDataset
    dataset = LeRobotDataset("local/dcoach-export", root=directory, video_backend="pyav")
    items = [dataset[index] for index in range(len(dataset))]
    arrays = {}
    for key in items[0]:
        if key == "task":
            arrays[key] = np.array([item[key] for item in items])
        else:
            arrays[key] = np.stack([np.asarray(item[key]) for item in items])
    arrays["meta.fps"] = np.array(dataset.fps)
    arrays["meta.total_episodes"] = np.array(dataset.meta.total_episodes)
    arrays["meta.episode_lengths"] = np.array([dataset.meta.episodes[i]["length"]
                                               for i in range(dataset.meta.total_episodes)])
    np.savez(out, **arrays)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
