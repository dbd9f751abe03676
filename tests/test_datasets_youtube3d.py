"""YouTube3D -> 2D crops, on a fixture in the dataset's JSON layout plus a vertex-groups file."""

import json

import cv2
import numpy as np
import pytest

from runtime.keypoints import KEYPOINT_NAMES, HandLandmark
from training.datasets import AnnotationError, open_dataset
from training.datasets.youtube3d import YouTube3DDataset, YouTubeCropConfig


@pytest.fixture
def youtube_files(tmp_path):
    rng = np.random.default_rng(6)
    vertices = np.column_stack([rng.uniform(200, 300, 778), rng.uniform(100, 180, 778), rng.uniform(-1, 1, 778)])
    groups = {name: [int(v) for v in rng.choice(778, size=10, replace=False)] for name in KEYPOINT_NAMES}
    frame = np.zeros((360, 480, 3), dtype=np.uint8)
    index_tip = vertices[groups["index_tip"], :2].mean(axis=0)
    cv2.circle(frame, (int(round(index_tip[0])), int(round(index_tip[1]))), 2, (255, 255, 255), -1)
    name = "youtube/VID/video/frames/12.png"
    (tmp_path / "youtube" / "VID" / "video" / "frames").mkdir(parents=True)
    cv2.imwrite(str(tmp_path / name), frame)
    data = {"images": [{"id": 3, "name": name, "width": 480, "height": 360}],
            "annotations": [{"id": 30, "image_id": 3, "is_left": 1, "vertices": vertices.tolist()}]}
    (tmp_path / "youtube_val.json").write_text(json.dumps(data))
    (tmp_path / "groups.json").write_text(json.dumps(groups))
    return tmp_path, vertices, groups, index_tip


def test_joints_are_vertex_group_means_and_crop_is_centred(youtube_files):
    root, *_ = youtube_files
    config = YouTubeCropConfig(shift=0.0)
    ds = YouTube3DDataset(root / "youtube_val.json", root, root / "groups.json", config)
    sample = ds[0]
    hand = sample.hands[0]
    assert sample.image.shape == (256, 256, 3) and hand.handedness == "left"
    kp = hand.keypoints
    # Without shift the keypoints' box is centred and its larger edge spans 256 / 1.5 px.
    (x1, y1), (x2, y2) = kp.min(axis=0), kp.max(axis=0)
    np.testing.assert_allclose([(x1 + x2) / 2, (y1 + y2) / 2], [127.5, 127.5], atol=1e-3)
    assert max(x2 - x1, y2 - y1) == pytest.approx(256 / 1.5, rel=1e-4)
    # The index tip is the mean of its group, and the dot drawn there lands on it in the crop.
    bright = np.argwhere(sample.image[..., 0] > 100)
    np.testing.assert_allclose(bright.mean(axis=0)[::-1], kp[HandLandmark.INDEX_TIP], atol=1.5)


def test_random_shift_is_deterministic_per_seed(youtube_files):
    root, *_ = youtube_files
    spec = f"youtube3d:{root / 'youtube_val.json'}:{root}:{root / 'groups.json'}"
    a, b, c = open_dataset(spec + ":1")[0], open_dataset(spec + ":1")[0], open_dataset(spec + ":2")[0]
    np.testing.assert_array_equal(a.hands[0].keypoints, b.hands[0].keypoints)
    assert not np.allclose(a.hands[0].keypoints, c.hands[0].keypoints)
    centre = (a.hands[0].keypoints.min(axis=0) + a.hands[0].keypoints.max(axis=0)) / 2
    assert np.abs(centre - 127.5).max() <= 0.1 * 256 + 1e-3


def test_groups_file_list_form_and_errors(youtube_files):
    root, _, groups, index_tip = youtube_files
    (root / "list.json").write_text(json.dumps([groups[n] for n in KEYPOINT_NAMES]))
    uncropped = YouTube3DDataset(root / "youtube_val.json", root, root / "list.json", YouTubeCropConfig(crop=False))
    assert uncropped[0].image.shape == (360, 480, 3)
    np.testing.assert_allclose(uncropped[0].hands[0].keypoints[HandLandmark.INDEX_TIP], index_tip, atol=1e-3)
    (root / "bad.json").write_text(json.dumps({**groups, "wrist": [900]}))
    with pytest.raises(AnnotationError, match=r"bad.json: record wrist: needs a non-empty list"):
        open_dataset(f"youtube3d:{root / 'youtube_val.json'}:{root}:{root / 'bad.json'}")
