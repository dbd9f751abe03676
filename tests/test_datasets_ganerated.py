"""GANeratedHands loader on a fixture in its format (NNNN_color_composed.png + NNNN_joint2D.txt)."""

import cv2
import numpy as np
import pytest

from runtime.keypoints import HandLandmark
from training.datasets import AnnotationError, open_dataset


@pytest.fixture
def ganerated_root(tmp_path):
    rng = np.random.default_rng(3)
    keypoints = {}
    for folder, frame in (("noObject/0001", "0001"), ("noObject/0001", "0002"), ("withObject/0002", "0001")):
        d = tmp_path / "data" / folder
        d.mkdir(parents=True, exist_ok=True)
        uv = rng.uniform(30, 220, size=(21, 2))
        (d / f"{frame}_joint2D.txt").write_text(",".join(f"{v:.6f}" for v in uv.reshape(-1)) + "\n")
        (d / f"{frame}_joint_pos.txt").write_text(",".join("0.1" for _ in range(63)) + "\n")
        cv2.imwrite(str(d / f"{frame}_color_composed.png"), rng.integers(0, 255, (256, 256, 3), dtype=np.uint8))
        keypoints[f"{folder}/{frame}"] = uv
    return tmp_path, keypoints


def test_ganerated_reads_2d_file_in_fasthand_order(ganerated_root):
    root, keypoints = ganerated_root
    ds = open_dataset(f"ganerated:{root}")
    assert len(ds) == 3
    sample = ds[2]  # sorted: noObject/0001/0001, noObject/0001/0002, withObject/0002/0001
    uv = keypoints["withObject/0002/0001"]
    hand = sample.hands[0]
    assert sample.image.shape == (256, 256, 3)
    # W, T0..T3, I0..I3, ...: the thumb tip (T3) is value pair 4, the pinky tip (L3) pair 20.
    np.testing.assert_allclose(hand.keypoints[HandLandmark.THUMB_TIP], uv[4], atol=1e-5)
    np.testing.assert_allclose(hand.keypoints[HandLandmark.PINKY_TIP], uv[20], atol=1e-5)
    assert hand.visible.all()


def test_ganerated_short_line_is_named(ganerated_root):
    root, _ = ganerated_root
    bad = root / "data" / "noObject" / "0001" / "0002_joint2D.txt"
    bad.write_text("1.0,2.0,3.0\n")
    with pytest.raises(AnnotationError, match=r"0002_joint2D.txt: record line 1: expected 42 numbers"):
        open_dataset(f"ganerated:{root}")[1]
