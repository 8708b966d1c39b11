"""What the encoder options cost a batch update, side by side in one run.

    python -m benchmarks.encoder_options_speed [--size 64] [--updates 300] [--variant B]

Agents with each option (random shift, keypoint head, keypoints of a 1x1 convolution's maps) and
one without take batch updates in turn on the same random buffer of images of the reacher's size,
encoder unfrozen (the dearest update: the policy and the autoencoder step). Printed per option:
parameters, the thread CPU time and the wall time of an update (median), and both as a ratio to
the update without options. Turns interleave, so that a change in the machine's load falls on every
option alike; the CPU time is the figure a loaded machine changes least.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time

import numpy as np
import torch

from dcoach.agent import AgentConfig, DCoachAgent
from dcoach.networks import NetworkConfig
from dcoach.session.cli_config import CompactRawDescriptionHelpFormatter, integer_in

OPTIONS: dict[str, dict] = {
    "none": {},
    "random shift 4": {"random_shift": 4},
    "keypoints (latent maps)": {"network": NetworkConfig(encoder_output="keypoints")},
    "keypoints (32 maps)": {"network": NetworkConfig(encoder_output="keypoints", keypoint_maps=32)},
}
"""Each option's AgentConfig settings beside the defaults."""


def agents(size: int, variant: str, seed: int = 0) -> dict[str, DCoachAgent]:
    """One agent per option, each with the same full buffer of random (size, size, 3) images."""
    rng = np.random.default_rng(seed)
    made = {}
    for name, settings in OPTIONS.items():
        config = dataclasses.replace(AgentConfig(variant=variant, ae_threshold=0.0), **settings)
        agent = DCoachAgent((size, size, 3), 2, config, seed=seed)
        made[name] = agent
    images = rng.integers(0, 256, (agent.config.buffer_capacity, size, size, 3), dtype=np.uint8)
    labels = rng.uniform(-1, 1, (agent.config.buffer_capacity, 2)).astype(np.float32)
    for agent in made.values():
        for image, label in zip(images, labels):
            agent.buffer.append(image, label)
    return made


def measure(size: int, updates: int, variant: str) -> list[str]:
    """Lines of a table: option, parameters, CPU and wall ms an update, ratios to no option."""
    learners = agents(size, variant)
    cpu: dict[str, list[float]] = {name: [] for name in learners}
    wall: dict[str, list[float]] = {name: [] for name in learners}
    for turn in range(updates + 20):
        for name, agent in learners.items():
            start_cpu, start_wall = time.thread_time(), time.perf_counter()
            agent._batch_update()
            if turn >= 20:  # the first updates warm caches and allocators
                cpu[name].append(time.thread_time() - start_cpu)
                wall[name].append(time.perf_counter() - start_wall)
    base_cpu, base_wall = statistics.median(cpu["none"]), statistics.median(wall["none"])
    lines = [f"{size}x{size}x3 images, variant {variant}, batch {learners['none'].config.batch_size}, "
             f"{updates} updates each, {torch.get_num_threads()} thread(s)",
             "| option | parameters | head's first layer | CPU ms / update | ratio | wall ms / update | ratio |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for name, agent in learners.items():
        parameters = sum(p.numel() for p in agent.network.parameters())
        first = agent.network.head.layers[0]
        median_cpu, median_wall = statistics.median(cpu[name]), statistics.median(wall[name])
        lines.append(f"| {name} | {parameters} | {first.in_features} x {first.out_features} | "
                     f"{median_cpu * 1e3:.2f} | {median_cpu / base_cpu:.2f} | {median_wall * 1e3:.2f} | "
                     f"{median_wall / base_wall:.2f} |")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.encoder_options_speed", description=__doc__,
                                     formatter_class=CompactRawDescriptionHelpFormatter)
    parser.add_argument("--size", type=integer_in(1), default=64,
                        help="image side in pixels (default: 64, the reacher's)")
    parser.add_argument("--updates", type=integer_in(1), default=300, help="batch updates per option (default: 300)")
    parser.add_argument("--variant", default="B", help="B: every update trains the autoencoder (default: B)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    print("\n".join(measure(args.size, args.updates, args.variant)))


if __name__ == "__main__":
    main()
