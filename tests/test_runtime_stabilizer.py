"""Box stabilizer: the paper's exponential average, track matching, resets and ids."""

import math

import numpy as np

from runtime.stabilizer import BoxStabilizer, exponential_weights, smooth_box


def paper_average(boxes_newest_first: list) -> np.ndarray:
    """P_cur = sum_k P_k e^-k / sum_j e^-j written out term by term."""
    num = sum(np.asarray(b, dtype=np.float64) * math.exp(-k) for k, b in enumerate(boxes_newest_first))
    return num / sum(math.exp(-j) for j in range(len(boxes_newest_first)))


def test_weights_follow_the_formula():
    w = exponential_weights(7)
    assert np.isclose(w.sum(), 1.0)
    assert np.allclose(w[1:] / w[:-1], math.exp(-1))
    assert np.isclose(w[0], 1 / sum(math.exp(-j) for j in range(7)))


def test_stabilised_box_is_the_average_of_the_current_and_previous_six():
    rng = np.random.default_rng(0)
    stabilizer = BoxStabilizer()
    base = np.array([100.0, 100.0, 200.0, 220.0])
    seen = []
    for _ in range(12):
        box = base + rng.uniform(-4, 4, 4)
        seen.insert(0, box)
        (out,) = stabilizer.update(box[None], [0.9])
        expected = paper_average(seen[:7])
        assert np.allclose(out.box, expected, atol=1e-3)
        assert np.allclose(out.raw_box, box, atol=1e-4)
    assert np.allclose(smooth_box(np.stack(seen[:7])), paper_average(seen[:7]), atol=1e-3)


def test_ids_are_stable_and_hands_are_not_mixed():
    stabilizer = BoxStabilizer()
    left = np.array([50.0, 50.0, 150.0, 170.0])
    right = np.array([400.0, 60.0, 500.0, 180.0])
    first = stabilizer.update(np.stack([left, right]), [0.9, 0.8])
    ids = {round(o.raw_box[0]): o.track_id for o in first}
    for step in range(1, 8):
        shift = np.array([2.0, 1.0, 2.0, 1.0]) * step
        out = stabilizer.update(np.stack([right + shift, left + shift]), [0.8, 0.9])
        assert out[0].track_id == ids[400] and out[1].track_id == ids[50]
        assert out[0].box[0] > 300 and out[1].box[0] < 200


def test_lost_hand_resets_its_track():
    stabilizer = BoxStabilizer()
    box = np.array([[100.0, 100.0, 200.0, 200.0]])
    first_id = stabilizer.update(box, [0.9])[0].track_id
    stabilizer.update(box + 10, [0.9])
    assert stabilizer.update(np.zeros((0, 4)), []) == []
    again = stabilizer.update(box + 100, [0.9])[0]
    assert again.track_id != first_id
    assert np.allclose(again.box, box + 100)


def test_jump_starts_a_new_track_without_averaging():
    stabilizer = BoxStabilizer()
    here = np.array([[100.0, 100.0, 200.0, 200.0]])
    there = np.array([[400.0, 300.0, 500.0, 400.0]])
    ids = {stabilizer.update(here, [0.9])[0].track_id for _ in range(5)}
    jumped = stabilizer.update(there, [0.9])[0]
    assert len(ids) == 1 and jumped.track_id not in ids
    assert np.allclose(jumped.box, there[0])


def test_history_zero_tracks_without_smoothing():
    stabilizer = BoxStabilizer(history=0)
    box = np.array([[100.0, 100.0, 200.0, 200.0]])
    a = stabilizer.update(box, [0.9])[0]
    b = stabilizer.update(box + 5, [0.9])[0]
    assert a.track_id == b.track_id
    assert np.allclose(b.box, box[0] + 5)
