"""RHD loader on a fixture written in RHD's on-disk format (anno_*.pickle + color/*.png)."""

import pickle

import cv2
import numpy as np
import pytest

from runtime.keypoints import HandLandmark
from training.datasets import AnnotationError, open_dataset


def _record(rng, left_visible=True, right_visible=False):
    uv_vis = np.zeros((42, 3), dtype=np.float32)
    uv_vis[:, :2] = rng.uniform(40, 280, size=(42, 2))
    uv_vis[:21, 2] = 1.0 if left_visible else 0.0
    uv_vis[21:, 2] = 1.0 if right_visible else 0.0
    return {"uv_vis": uv_vis, "xyz": rng.uniform(-0.1, 0.1, size=(42, 3)).astype(np.float32),
            "K": np.array([[280.0, 0, 160], [0, 280.0, 160], [0, 0, 1]], dtype=np.float32)}


@pytest.fixture
def rhd_root(tmp_path):
    rng = np.random.default_rng(0)
    records = {0: _record(rng), 7: _record(rng, left_visible=False, right_visible=True)}
    records[0]["uv_vis"][20, 2] = 0.0  # left pinky MCP occluded
    split = tmp_path / "training"
    (split / "color").mkdir(parents=True)
    with open(split / "anno_training.pickle", "wb") as f:
        pickle.dump(records, f, protocol=2)
    for sample_id in records:
        cv2.imwrite(str(split / "color" / f"{sample_id:05d}.png"), rng.integers(0, 255, (320, 320, 3), dtype=np.uint8))
    return tmp_path, records


def test_rhd_reorders_fingers_tip_to_mcp_into_fasthand_order(rhd_root):
    root, records = rhd_root
    ds = open_dataset(f"rhd:{root}")
    assert len(ds) == 2
    sample = ds[0]
    assert sample.image.shape == (320, 320, 3) and sample.image.dtype == np.uint8
    (hand,) = sample.hands
    uv = records[0]["uv_vis"]
    assert hand.handedness == "left"
    np.testing.assert_allclose(hand.keypoints[HandLandmark.WRIST], uv[0, :2])
    # RHD joint 1 is the left thumb tip, joint 4 the thumb base, joint 17 the pinky tip.
    np.testing.assert_allclose(hand.keypoints[HandLandmark.THUMB_TIP], uv[1, :2])
    np.testing.assert_allclose(hand.keypoints[HandLandmark.THUMB_CMC], uv[4, :2])
    np.testing.assert_allclose(hand.keypoints[HandLandmark.INDEX_TIP], uv[5, :2])
    np.testing.assert_allclose(hand.keypoints[HandLandmark.PINKY_TIP], uv[17, :2])
    np.testing.assert_allclose(hand.keypoints[HandLandmark.PINKY_MCP], uv[20, :2])
    assert not hand.visible[HandLandmark.PINKY_MCP] and hand.visible.sum() == 20
    np.testing.assert_allclose(hand.keypoints_3d[HandLandmark.THUMB_TIP], records[0]["xyz"][1])
    x1, y1, x2, y2 = hand.box
    pts = hand.keypoints[hand.visible]
    assert x1 <= pts[:, 0].min() and x2 >= pts[:, 0].max() and y1 <= pts[:, 1].min() and y2 >= pts[:, 1].max()


def test_rhd_right_hand_uses_rows_21_to_41(rhd_root):
    root, records = rhd_root
    (hand,) = open_dataset(f"rhd:{root}:training")[1].hands
    assert hand.handedness == "right"
    np.testing.assert_allclose(hand.keypoints[HandLandmark.THUMB_TIP], records[7]["uv_vis"][22, :2])


def test_rhd_malformed_record_names_file_and_record(tmp_path):
    (tmp_path / "training").mkdir()
    with open(tmp_path / "training" / "anno_training.pickle", "wb") as f:
        pickle.dump({3: {"uv_vis": np.zeros((21, 3)), "xyz": np.zeros((42, 3))}}, f)
    with pytest.raises(AnnotationError, match=r"anno_training.pickle: record 3: 'uv_vis' has shape"):
        open_dataset(f"rhd:{tmp_path}")
