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


def test_source_balanced_labels_draw_sources_by_size_power(tmp_path):
    """Nine images of one source and one of another: at power 0 each source gets half
    the indices, at power 1 they keep their sizes; unknown powers are refused."""
    (tmp_path / "images").mkdir()
    kp = np.column_stack([np.linspace(10, 50, 21), np.linspace(10, 50, 21), np.ones(21)]).tolist()
    records = []
    for i in range(10):
        source = "teacher:mediapipe:" + ("big/a" if i < 9 else "small/b") + f"/{i}.jpg"
        cv2.imwrite(str(tmp_path / "images" / f"{i}.jpg"), np.full((60, 60, 3), i * 20, np.uint8))
        records.append({"image": f"images/{i}.jpg", "hands": [{"keypoints": kp, "box": [5, 5, 55, 55],
                                                              "source": source}]})
    (tmp_path / "labels.json").write_text(json.dumps(records))
    equal = open_dataset(f"labels-by-source:{tmp_path}:0")
    origins = [equal[i].source.split(":")[2].split("/")[0] for i in range(len(equal))]
    assert len(equal) == 10 and origins.count("small") == 5 and origins.count("big") == 5
    assert equal.shares == {"big": 0.5, "small": 0.5}
    assert sorted(int(equal.order[i]) for i in range(10) if origins[i] == "big") == [0, 1, 2, 3, 4]
    plain = open_dataset(f"labels-by-source:{tmp_path}:1")
    assert sorted(plain.order.tolist()) == list(range(10))
    assert open_dataset(f"labels-by-source:{tmp_path}").shares["big"] == pytest.approx(3 / 4)
    with pytest.raises(ValueError, match=r"in \[0, 1\]"):
        open_dataset(f"labels-by-source:{tmp_path}:2")
    with pytest.raises(ValueError, match="POWER must be a number"):
        open_dataset(f"labels-by-source:{tmp_path}:half")


def test_balanced_views_give_backs_of_hands_half_of_each_source(tmp_path):
    """One source of eight palms and two backs of right hands, another of palms only: with
    ``views`` the first source's backs take half of its share; the second keeps its own."""
    (tmp_path / "images").mkdir()
    palm = np.zeros((21, 3))
    palm[:, 2] = 1
    palm[0, :2], palm[5, :2], palm[17, :2] = (30, 55), (40, 20), (20, 22)  # right palm, fingers up
    back = palm.copy()
    back[[5, 17]] = back[[17, 5]]
    records = []
    for i in range(14):
        source, keypoints = ("a", back if i in (3, 7) else palm) if i < 10 else ("b", palm)
        cv2.imwrite(str(tmp_path / "images" / f"{i}.jpg"), np.full((60, 60, 3), i * 10, np.uint8))
        records.append({"image": f"images/{i}.jpg", "hands": [{"keypoints": keypoints.tolist(), "box": [5, 5, 55, 55],
                                                              "source": f"teacher:mediapipe:{source}/{i}.jpg",
                                                              "handedness": "right"}]})
    (tmp_path / "labels.json").write_text(json.dumps(records))
    balanced = open_dataset(f"labels-by-source:{tmp_path}:1:views")
    drawn = balanced.order.tolist()
    assert balanced.back_share == pytest.approx(10 / 14 / 2)
    assert sum(drawn.count(i) for i in (3, 7)) == 5 and sum(drawn.count(i) for i in range(10, 14)) == 4
    assert drawn != sorted(drawn) and drawn == open_dataset(f"labels-by-source:{tmp_path}:1:views").order.tolist()
    assert open_dataset(f"labels-by-source:{tmp_path}:1").back_share == 0.0
    with pytest.raises(ValueError, match="'views'"):
        open_dataset(f"labels-by-source:{tmp_path}:1:backs")
