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


def wrapped_buffer(capacity: int = 5, appended: int = 13) -> CorrectionsBuffer:
    """A buffer that has filled and wrapped (the oldest pair is mid-way through its slots)."""
    buffer = CorrectionsBuffer(capacity=capacity, obs_shape=(8, 8, 3), action_size=2)
    for value in range(appended):
        buffer.append(image(value), np.array([value, 0], dtype=np.float32), weight=1.0 / (value + 1))
    return buffer


def drawn(buffer: CorrectionsBuffer, seed: int = 7, draws: int = 6) -> list[tuple[np.ndarray, ...]]:
    rng = np.random.default_rng(seed)
    return [buffer.draw(4, rng) for _ in range(draws)]


def test_a_wrapped_buffer_draws_the_same_pairs_after_a_state_round_trip():
    buffer = wrapped_buffer()
    assert buffer.next_index != 0  # wrapped: slot 0 no longer holds the oldest pair
    restored = CorrectionsBuffer(capacity=5, obs_shape=(8, 8, 3), action_size=2)
    restored.load_state_dict(buffer.state_dict())
    assert (len(restored), restored.next_index) == (len(buffer), buffer.next_index)
    before, after = drawn(buffer), drawn(restored)
    assert len({int(v) for images, _, _ in before for v in images[:, 0, 0, 0]}) > 1
    for batch, again in zip(before, after):
        for a, b in zip(batch, again):  # images, labels, weights
            np.testing.assert_array_equal(a, b)
    for target in (buffer, restored):  # and they go on evicting the same pair
        target.append(image(99), np.array([99, 0], dtype=np.float32))
    for a, b in zip(buffer.ordered(), restored.ordered()):
        np.testing.assert_array_equal(a, b)
    for batch, again in zip(drawn(buffer, seed=3), drawn(restored, seed=3)):
        for a, b in zip(batch, again):
            np.testing.assert_array_equal(a, b)


def test_the_state_of_a_buffer_that_has_not_filled_keeps_only_its_pairs():
    buffer = wrapped_buffer(capacity=10, appended=4)
    state = buffer.state_dict()
    assert state["images"].shape == (4, 8, 8, 3) and (state["size"], state["next_index"]) == (4, 4)
    restored = CorrectionsBuffer(capacity=10, obs_shape=(8, 8, 3), action_size=2)
    restored.load_state_dict(state)
    for a, b in zip(drawn(buffer), drawn(restored)):
        for x, y in zip(a, b):
            np.testing.assert_array_equal(x, y)


def test_a_state_saved_oldest_first_still_loads_its_pairs_in_order():
    buffer = wrapped_buffer()
    images, labels = buffer.ordered()
    old = {"capacity": 5, "images": images, "labels": labels}  # the earlier form: oldest first, no weights
    restored = CorrectionsBuffer(capacity=5, obs_shape=(8, 8, 3), action_size=2)
    restored.load_state_dict(old)
    for a, b in zip(buffer.ordered(), restored.ordered()):
        np.testing.assert_array_equal(a, b)
    assert np.all(restored.weights == 1.0) and restored.next_index == 0


def test_a_state_that_does_not_fit_the_buffer_is_refused():
    state = wrapped_buffer().state_dict()
    with pytest.raises(ConfigError, match="capacity 5, this one 6"):
        CorrectionsBuffer(capacity=6, obs_shape=(8, 8, 3), action_size=2).load_state_dict(state)
    with pytest.raises(ConfigError, match="inconsistent"):
        CorrectionsBuffer(capacity=5, obs_shape=(8, 8, 3), action_size=2).load_state_dict({**state, "size": 2})
    with pytest.raises(ConfigError, match="images have shape"):
        CorrectionsBuffer(capacity=5, obs_shape=(4, 4, 3), action_size=2).load_state_dict(state)
