import os

# Offscreen rendering on the Mesa driver; must be set before mujoco is imported.
os.environ.setdefault("MUJOCO_GL", "egl")

import torch  # noqa: E402

torch.set_num_threads(1)
