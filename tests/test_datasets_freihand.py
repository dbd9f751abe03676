"""FreiHAND loader on a fixture in FreiHAND's format (training_K.json, training_xyz.json, training/rgb/)."""

import json

import cv2
import numpy as np
import pytest

from runtime.keypoints import HandLandmark
from training.datasets import AnnotationError, open_dataset


@pytest.fixture
def freihand_root(tmp_path):
    rng = np.random.default_rng(2)
    n = 2
    cameras = [[[480.0 + 10 * i, 0.0, 112.0], [0.0, 480.0, 112.0], [0.0, 0.0, 1.0]] for i in range(n)]
    xyz = rng.uniform(-0.04, 0.04, size=(n, 21, 3))
    xyz[..., 2] += 0.6
    (tmp_path / "training_K.json").write_text(json.dumps(cameras))
    (tmp_path / "training_xyz.json").write_text(json.dumps(xyz.tolist()))
    rgb = tmp_path / "training" / "rgb"
    rgb.mkdir(parents=True)
    for i in range(2 * n):  # two of the four versions are on disk
        cv2.imwrite(str(rgb / f"{i:08d}.jpg"), rng.integers(0, 255, (224, 224, 3), dtype=np.uint8))
    return tmp_path, np.array(cameras), xyz


def test_freihand_projects_xyz_with_k_and_repeats_annotations_per_version(freihand_root):
    root, cameras, xyz = freihand_root
    ds = open_dataset(f"freihand:{root}")
    assert len(ds) == 4
    for index in (1, 3):  # image 3 is the second version of annotation 1
        hand = ds[index].hands[0]
        tip = cameras[1] @ xyz[1, HandLandmark.INDEX_TIP]
        # FreiHAND is already in FastHand order: index tip is joint 8.
        np.testing.assert_allclose(hand.keypoints[8], tip[:2] / tip[2], atol=1e-3)
        assert hand.handedness == "right" and hand.visible.all()
    assert ds[0].image.shape == (224, 224, 3)


def test_freihand_bad_entry_is_named(tmp_path):
    (tmp_path / "training_K.json").write_text(json.dumps([np.eye(3).tolist()]))
    (tmp_path / "training_xyz.json").write_text(json.dumps([[[0, 0, 1]] * 20]))
    with pytest.raises(AnnotationError, match=r"training_xyz.json: record 0: expected a 21x3"):
        open_dataset(f"freihand:{tmp_path}")
