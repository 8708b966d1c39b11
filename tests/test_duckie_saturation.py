"""benchmarks.duckie_saturation: a head driven into saturation is told apart from one that answers its image."""

import numpy as np
import torch

from benchmarks.duckie_saturation import SATURATED, saturation
from dcoach.networks import DCoachNetwork


def frames(seed: int) -> list[np.ndarray]:
    """Two 'episodes' of varied 64x64 grey frames."""
    rng = np.random.default_rng(seed)
    return [rng.integers(0, 256, (12, 64, 64, 1), dtype=np.uint8) for _ in range(2)]


def test_a_saturated_head_is_measured_as_one_that_ignores_its_image():
    torch.manual_seed(0)
    network = DCoachNetwork((64, 64, 1), 2).eval()
    fresh = saturation(network, frames(0))
    assert fresh.frames == 24 and len(fresh.hidden_saturated) == len(network.config.hidden_units)
    assert max(fresh.hidden_saturated) < 0.1 and max(fresh.output_saturated) < 0.1
    linear = [layer for layer in network.head.layers if isinstance(layer, torch.nn.Linear)]
    with torch.no_grad():  # what labels held at the bounds do to a head: units pinned whatever the image
        for layer in linear[:-1]:
            layer.bias.fill_(50.0)
        linear[-1].weight.mul_(100.0)
        linear[-1].bias.mul_(100.0)
    stuck = saturation(network, frames(0))
    assert min(stuck.hidden_saturated) > 0.9 and min(stuck.output_saturated) == 1.0
    assert all(abs(mean) > SATURATED for mean in stuck.action_mean) and max(stuck.action_std) < 1e-3
    assert min(stuck.output_preactivation) > 10 * max(fresh.output_preactivation)
