"""Sequences of the data engine: smooth motion, hand always in view and fairly large, determinism."""

import numpy as np
import pytest

from training.synth.sequence import render_sequence


def test_sequence_is_smooth_and_keeps_the_hand_in_view():
    frames = list(render_sequence(90, seed=3))
    assert len(frames) == 90
    kps = []
    for s in frames:
        assert s.image.shape == (480, 640, 3) and s.image.dtype == np.uint8
        assert len(s.hands) == 1
        x1, y1, x2, y2 = s.hands[0].box
        assert 0 <= x1 and x2 <= 639.5 and 0 <= y1 and y2 <= 479.5
        assert 60 <= max(x2 - x1, y2 - y1) <= 320
        assert s.hands[0].visible.sum() >= 5
        kps.append(s.hands[0].keypoints)
    step = np.linalg.norm(np.diff(np.array(kps), axis=0), axis=2)  # (89, 21) pixels per frame
    assert step.max() < 15.0
    assert np.median(step) > 0.2  # it does move
    # Articulation: finger keypoints move relative to the wrist over the sequence.
    rel = np.array(kps)[:, 5:] - np.array(kps)[:, :1]
    assert np.ptp(rel, axis=0).max() > 20


def test_sequence_is_deterministic_and_seeds_differ():
    a = list(render_sequence(3, seed=8))
    b = list(render_sequence(3, seed=8))
    for fa, fb in zip(a, b):
        np.testing.assert_array_equal(fa.image, fb.image)
        np.testing.assert_array_equal(fa.hands[0].keypoints, fb.hands[0].keypoints)
    assert not np.array_equal(a[0].image, next(render_sequence(1, seed=9)).image)


def test_two_hand_sequence_and_other_sizes():
    frames = list(render_sequence(5, seed=1, size=(320, 240), num_hands=2))
    assert frames[0].image.shape == (240, 320, 3)
    assert all(len(s.hands) == 2 for s in frames)
    assert {h.handedness for h in frames[0].hands} == {"left", "right"}
    with pytest.raises(ValueError, match="num_hands"):
        next(render_sequence(2, num_hands=3))
