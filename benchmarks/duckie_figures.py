"""The pictures of docs/duckie.md, drawn by the task's own MuJoCo scene: the map seen from above
with the robot at A, and what its camera sees there (the 160x120 frame and the policy's 64x64 grey
image).

    python -m benchmarks.duckie_figures [--out docs/figures]
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import cv2  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from dcoach.session.cli_config import CompactRawDescriptionHelpFormatter  # noqa: E402


def top_view(env, height: int = 480, width: int = 720) -> np.ndarray:
    """The map straight from above, robot included, uint8 (height, width, 3)."""
    model = env.model.__copy__()
    model.vis.global_.offwidth, model.vis.global_.offheight = width, height
    low, high = env.curve.bounds()
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.lookat[:] = [*(low + high) / 2, 0.0]
    camera.distance, camera.elevation, camera.azimuth = 3.6, -90.0, 90.0
    with mujoco.Renderer(model, height=height, width=width) as renderer:
        renderer.update_scene(env.data, camera=camera)
        return renderer.render()


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.duckie_figures", description=__doc__,
                                     formatter_class=CompactRawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=Path("docs/figures"), metavar="DIR",
                        help="where the PNGs go (default: %(default)s)")
    args = parser.parse_args()
    from dcoach.duckie import make_env
    env = make_env()
    observation, info = env.reset(seed=0)
    for _ in range(45):  # 1.5 s along from the start, into the first curve's view
        observation, _, _, _, info = env.step(info["teacher_action"])
    frame = env.camera_image(120, 160)
    grey = cv2.resize(observation[:, :, 0], (240, 240), interpolation=cv2.INTER_NEAREST)
    frame = cv2.resize(frame, (320, 240), interpolation=cv2.INTER_AREA)
    camera = np.concatenate([frame, np.full((240, 8, 3), 255, np.uint8), np.repeat(grey[:, :, None], 3, axis=2)], axis=1)
    args.out.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(args.out / "duckie-camera.png"), camera[:, :, ::-1])
    cv2.imwrite(str(args.out / "duckie-map.png"), top_view(env)[:, :, ::-1])
    env.close()
    print(f"wrote {args.out / 'duckie-camera.png'} and {args.out / 'duckie-map.png'}")


if __name__ == "__main__":
    main()
