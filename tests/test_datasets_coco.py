"""COCO-style loader on fixtures in the COCO-WholeBody and mmpose hand (OneHand10K) layouts."""

import json

import cv2
import numpy as np
import pytest

from runtime.keypoints import HandLandmark
from training.datasets import AnnotationError, open_dataset


def _kpts(rng, v=2):
    triples = np.column_stack([rng.uniform(10, 90, size=(21, 2)), np.full(21, v)])
    return triples


def _write_images(folder, names, rng):
    folder.mkdir(exist_ok=True)
    for name in names:
        cv2.imwrite(str(folder / name), rng.integers(0, 255, (100, 120, 3), dtype=np.uint8))


def test_wholebody_left_and_right_hands(tmp_path):
    rng = np.random.default_rng(4)
    left, right = _kpts(rng), _kpts(rng)
    left[HandLandmark.THUMB_TIP, 2] = 1  # labelled but occluded: still scored
    right[HandLandmark.PINKY_TIP, 2] = 0  # not labelled
    data = {
        "images": [{"id": 5, "file_name": "a.jpg", "width": 120, "height": 100},
                   {"id": 6, "file_name": "b.jpg", "width": 120, "height": 100}],
        "annotations": [
            {"id": 50, "image_id": 5, "lefthand_kpts": left.reshape(-1).tolist(), "lefthand_box": [10, 20, 30, 40],
             "lefthand_valid": True, "righthand_kpts": right.reshape(-1).tolist(), "righthand_box": [50, 10, 20, 20],
             "righthand_valid": True, "keypoints": [0] * 51},
            {"id": 51, "image_id": 6, "lefthand_kpts": [0] * 63, "lefthand_box": [0, 0, 0, 0], "lefthand_valid": False,
             "righthand_kpts": [0] * 63, "righthand_box": [0, 0, 0, 0], "righthand_valid": False},
        ],
    }
    (tmp_path / "wb.json").write_text(json.dumps(data))
    _write_images(tmp_path / "img", ["a.jpg", "b.jpg"], rng)
    ds = open_dataset(f"coco:{tmp_path / 'wb.json'}:{tmp_path / 'img'}")
    assert len(ds) == 1  # image 6 has no valid hand
    lh, rh = ds[0].hands
    assert (lh.handedness, rh.handedness) == ("left", "right")
    np.testing.assert_allclose(lh.box, [10, 20, 40, 60])
    np.testing.assert_allclose(rh.keypoints[HandLandmark.INDEX_TIP], right[8, :2], atol=1e-4)
    assert lh.visible[HandLandmark.THUMB_TIP] and not rh.visible[HandLandmark.PINKY_TIP]
    assert ds[0].image.shape == (100, 120, 3)


def test_mmpose_onehand10k_layout(tmp_path):
    rng = np.random.default_rng(5)
    kpts = _kpts(rng, v=1)
    data = {"images": [{"id": 1, "file_name": "sub/1.jpg", "height": 100, "width": 120}],
            "annotations": [{"id": 9, "image_id": 1, "category_id": 1, "iscrowd": 0, "num_keypoints": 21,
                             "keypoints": kpts.reshape(-1).tolist(), "bbox": [5.0, 6.0, 50.0, 60.0]}],
            "categories": [{"id": 1, "name": "hand"}]}
    (tmp_path / "onehand10k_test.json").write_text(json.dumps(data))
    (tmp_path / "img").mkdir()
    _write_images(tmp_path / "img" / "sub", ["1.jpg"], rng)
    (hand,) = open_dataset(f"coco:{tmp_path / 'onehand10k_test.json'}:{tmp_path / 'img'}")[0].hands
    assert hand.handedness == "unknown" and hand.visible.all()
    np.testing.assert_allclose(hand.box, [5, 6, 55, 66])
    np.testing.assert_allclose(hand.keypoints[HandLandmark.WRIST], kpts[0, :2], atol=1e-4)


def test_body_keypoints_are_rejected_with_the_record(tmp_path):
    data = {"images": [{"id": 1, "file_name": "1.jpg"}],
            "annotations": [{"id": 77, "image_id": 1, "keypoints": [0] * 51, "bbox": [0, 0, 1, 1]}]}
    (tmp_path / "person.json").write_text(json.dumps(data))
    with pytest.raises(AnnotationError, match=r"person.json: record 77: 'keypoints' has 51 numbers"):
        open_dataset(f"coco:{tmp_path / 'person.json'}:{tmp_path}")


def test_broken_json_names_the_file(tmp_path):
    (tmp_path / "broken.json").write_text('{"images": [')
    with pytest.raises(AnnotationError, match=r"broken.json: record -: not valid JSON"):
        open_dataset(f"coco:{tmp_path / 'broken.json'}:{tmp_path}")
