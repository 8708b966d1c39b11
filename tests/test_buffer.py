import numpy as np
import pytest

from dcoach import ConfigError, CorrectionsBuffer


def image(value: int) -> np.ndarray:
    return np.full((8, 8, 3), value, dtype=np.uint8)


def test_evicts_first_in_first_out():
    buffer = CorrectionsBuffer(capacity=3, obs_shape=(8, 8, 3), action_size=2)
    for value in range(5):
        buffer.append(image(value), np.array([value, -value], dtype=np.float32))
    images, labels = buffer.ordered()
    assert len(buffer) == 3
    assert [int(i[0, 0, 0]) for i in images] == [2, 3, 4]
    assert labels[:, 0].tolist() == [2.0, 3.0, 4.0]


def test_images_are_stored_as_uint8_and_samples_come_from_the_buffer():
    buffer = CorrectionsBuffer(capacity=10, obs_shape=(8, 8, 3), action_size=2)
    for value in (7, 9):
        buffer.append(image(value), np.array([value, 0], dtype=np.float32))
    images, labels = buffer.sample(50, np.random.default_rng(0))
    assert images.dtype == np.uint8 and images.shape == (50, 8, 8, 3)
    assert set(images[:, 0, 0, 0].tolist()) == {7, 9}
    assert np.all(images[:, 0, 0, 0] == labels[:, 0])


def test_state_round_trip_keeps_order_and_eviction():
    buffer = CorrectionsBuffer(capacity=3, obs_shape=(8, 8, 3), action_size=2)
    for value in range(4):
        buffer.append(image(value), np.array([value, 0], dtype=np.float32))
    restored = CorrectionsBuffer(capacity=3, obs_shape=(8, 8, 3), action_size=2)
    restored.load_state_dict(buffer.state_dict())
    restored.append(image(9), np.array([9, 0], dtype=np.float32))
    buffer.append(image(9), np.array([9, 0], dtype=np.float32))
    for a, b in zip(buffer.ordered(), restored.ordered()):
        np.testing.assert_array_equal(a, b)


def test_bad_capacity_and_empty_sample_are_refused():
    with pytest.raises(ConfigError, match="capacity"):
        CorrectionsBuffer(capacity=0, obs_shape=(8, 8, 3), action_size=2)
    with pytest.raises(ConfigError, match="empty"):
        CorrectionsBuffer(capacity=2, obs_shape=(8, 8, 3), action_size=2).sample(1, np.random.default_rng(0))
