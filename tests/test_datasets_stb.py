"""STB loader on a fixture in STB's format: labels/<seq>_SK.mat (handPara 3x21xN, mm, depth camera)."""

import cv2
import numpy as np
import pytest
import scipy.io

from runtime.keypoints import HandLandmark
from training.datasets import AnnotationError, open_dataset
from training.datasets.stb import PALM_TO_WRIST, SK_COLOUR_K, SK_ROTATION_VECTOR, SK_TRANSLATION_MM


def _rodrigues(vector):
    theta = np.linalg.norm(vector)
    k = np.asarray(vector) / theta
    cross = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(theta) * cross + (1 - np.cos(theta)) * cross @ cross


@pytest.fixture
def stb_root(tmp_path):
    rng = np.random.default_rng(1)
    frames = 3
    colour = np.empty((frames, 21, 3))
    colour[..., :2] = rng.uniform(-60, 60, size=(frames, 21, 2))
    colour[..., 2] = rng.uniform(350, 450, size=(frames, 21))
    rotation = _rodrigues(SK_ROTATION_VECTOR)
    depth = colour @ rotation.T + SK_TRANSLATION_MM  # inverse of the benchmark's depth -> colour transform
    (tmp_path / "labels").mkdir()
    scipy.io.savemat(tmp_path / "labels" / "B1Counting_SK.mat", {"handPara": depth.transpose(2, 1, 0)})
    images = tmp_path / "images" / "B1Counting"
    images.mkdir(parents=True)
    for i in range(frames):
        cv2.imwrite(str(images / f"SK_color_{i}.png"), rng.integers(0, 255, (480, 640, 3), dtype=np.uint8))
    return tmp_path, colour


def _project(point):
    uvw = SK_COLOUR_K @ point
    return uvw[:2] / uvw[2]


def test_stb_projects_reorders_and_extrapolates_the_wrist(stb_root):
    root, colour = stb_root
    ds = open_dataset(f"stb:{root}:B1Counting")
    assert len(ds) == 3
    hand = ds[1].hands[0]
    joints = colour[1]
    assert ds[1].image.shape == (480, 640, 3) and hand.handedness == "left"
    # STB order: 0 palm, 1-4 pinky MCP..tip, 5-8 ring, 9-12 middle, 13-16 index, 17-20 thumb.
    np.testing.assert_allclose(hand.keypoints[HandLandmark.INDEX_TIP], _project(joints[16]), atol=1e-3)
    np.testing.assert_allclose(hand.keypoints[HandLandmark.THUMB_CMC], _project(joints[17]), atol=1e-3)
    np.testing.assert_allclose(hand.keypoints[HandLandmark.PINKY_MCP], _project(joints[1]), atol=1e-3)
    np.testing.assert_allclose(hand.keypoints[HandLandmark.MIDDLE_MCP], _project(joints[9]), atol=1e-3)
    wrist = joints[0] + PALM_TO_WRIST * (joints[0] - joints[9])
    np.testing.assert_allclose(hand.keypoints[HandLandmark.WRIST], _project(wrist), atol=1e-3)
    np.testing.assert_allclose(hand.keypoints_3d[HandLandmark.WRIST], wrist / 1000, atol=1e-6)
    assert hand.visible.all()


def test_stb_missing_sequence_file_and_bad_shape(tmp_path):
    (tmp_path / "labels").mkdir()
    with pytest.raises(FileNotFoundError, match="B2Counting_SK.mat"):
        open_dataset(f"stb:{tmp_path}:B2Counting")
    scipy.io.savemat(tmp_path / "labels" / "B2Counting_SK.mat", {"handPara": np.zeros((3, 20, 4))})
    with pytest.raises(AnnotationError, match=r"B2Counting_SK.mat: record handPara: has shape \(3, 20, 4\)"):
        open_dataset(f"stb:{tmp_path}:B2Counting")
    with pytest.raises(ValueError, match="unknown STB sequence"):
        open_dataset(f"stb:{tmp_path}:B9Dancing")
