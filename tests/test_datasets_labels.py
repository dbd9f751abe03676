"""labels.json datasets (data-engine output, real_val) through the registry, read lazily."""

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from runtime.keypoints import HandLandmark
from training.datasets import open_dataset

REAL_VAL = Path(__file__).resolve().parents[2] / "shared" / "data" / "real_val"


@pytest.fixture
def labels_folder(tmp_path):
    """Two records in the real_val layout; the second image is not on disk."""
    rng = np.random.default_rng(8)
    kp = np.column_stack([rng.uniform(20, 100, (21, 2)), np.ones(21)])
    kp[HandLandmark.RING_TIP, 2] = 0
    (tmp_path / "images").mkdir()
    cv2.imwrite(str(tmp_path / "images" / "a.jpg"), rng.integers(0, 255, (120, 160, 3), dtype=np.uint8))
    records = [{"image": "images/a.jpg", "width": 160, "height": 120,
                "hands": [{"keypoints": kp.tolist(), "box": [15, 15, 105, 105], "source": "freihand",
                           "human_labelled": True, "label_kind": "semi-auto"}]},
               {"image": "images/missing.jpg", "hands": []}]
    (tmp_path / "labels.json").write_text(json.dumps(records))
    return tmp_path, kp


def test_labels_folder_is_read_lazily_in_project_order(labels_folder):
    folder, kp = labels_folder
    ds = open_dataset(f"labels:{folder}")  # opening does not touch the missing image
    assert len(ds) == 2
    sample = ds[0]
    (hand,) = sample.hands
    assert sample.image.shape == (120, 160, 3)
    np.testing.assert_allclose(hand.keypoints[HandLandmark.INDEX_TIP], kp[8, :2])
    assert not hand.visible[HandLandmark.RING_TIP] and hand.visible.sum() == 20
    np.testing.assert_allclose(hand.box, [15, 15, 105, 105])
    hand.keypoints[:] = 0  # editing a sample leaves the dataset intact
    np.testing.assert_allclose(ds[0].hands[0].keypoints[8], kp[8, :2])
    with pytest.raises(FileNotFoundError, match="missing.jpg"):
        ds[1]
    assert len(open_dataset(f"labels:{folder / 'labels.json'}")) == 2


def test_malformed_record_names_file_and_record(tmp_path):
    (tmp_path / "labels.json").write_text(json.dumps([{"image": "x.jpg", "hands": [{"keypoints": [[0, 0, 1]] * 20}]}]))
    with pytest.raises(ValueError, match=r"labels.json record 0 hand 0: 'keypoints' must be 21 rows"):
        open_dataset(f"labels:{tmp_path}")


@pytest.mark.skipif(not (REAL_VAL / "labels.json").is_file(), reason="shared real_val data not present")
def test_real_val_opens():
    ds = open_dataset(f"labels:{REAL_VAL}")
    sample = ds[0]
    assert len(ds) >= 1 and sample.image.ndim == 3 and sample.hands
    hand = sample.hands[0]
    x1, y1, x2, y2 = hand.box
    inside = (hand.keypoints[:, 0] >= x1 - 1) & (hand.keypoints[:, 0] <= x2 + 1)
    assert inside.mean() > 0.9  # keypoints lie in the labelled box
