"""The data engine through the registry: synth-crops / synth-frames specs render deterministic samples."""

import numpy as np

from training.datasets import open_dataset


def test_synth_crops_are_deterministic_per_seed_and_index():
    ds = open_dataset("synth-crops:4:3")
    assert len(ds) == 4
    a, b = ds[1], open_dataset("synth-crops:4:3")[1]
    assert a.image.shape == (256, 256, 3) and a.image.dtype == np.uint8 and len(a.hands) == 1
    np.testing.assert_array_equal(a.image, b.image)
    np.testing.assert_array_equal(a.hands[0].keypoints, b.hands[0].keypoints)
    assert not np.array_equal(a.image, open_dataset("synth-crops:4:4")[1].image)
    assert a.source.startswith("synth-crops:4:3/1")


def test_synth_frames_are_full_frames():
    sample = open_dataset("synth-frames:1")[0]
    assert sample.image.shape == (480, 640, 3)
    for hand in sample.hands:
        assert hand.keypoints.shape == (21, 2) and hand.box.shape == (4,)
