"""The dataset format (images/ + labels.json): round trip, the real_val file as it is, clear errors."""

import json
from pathlib import Path

import numpy as np
import pytest

from training.labels_json import iter_records, read_labels, write_labels
from training.sample import HandAnnotation, Sample

REAL_VAL = Path("/work/shared/data/real_val/labels.json")


def _hand(seed: int, with_3d: bool) -> HandAnnotation:
    rng = np.random.default_rng(seed)
    kp = rng.uniform(0, 60, size=(21, 2))
    return HandAnnotation(kp, rng.random(21) > 0.3, [1.0, 2.0, 50.5, 60.25], "left" if seed % 2 else "right",
                          rng.uniform(0.1, 1.0, size=(21, 3)) if with_3d else None)


def test_write_then_read_round_trips(tmp_path):
    import cv2

    (tmp_path / "images").mkdir()
    samples = []
    for i in range(3):
        img = np.full((64, 80, 3), 40 * i, np.uint8)
        cv2.imwrite(str(tmp_path / f"images/{i}.png"), img)
        samples.append((Sample(img, [_hand(i, i != 1)] * (i % 2 + 1), "synth:test"), f"images/{i}.png"))
    write_labels(tmp_path, samples, {"generator": "test", "count": 3})
    assert json.loads((tmp_path / "info.json").read_text())["count"] == 3
    back = read_labels(tmp_path)
    assert len(back) == 3
    for (orig, _), got in zip(samples, back):
        np.testing.assert_array_equal(got.image, orig.image)
        assert got.source == "synth:test" and len(got.hands) == len(orig.hands)
        for a, b in zip(orig.hands, got.hands):
            np.testing.assert_allclose(b.keypoints, a.keypoints, atol=1e-3)
            np.testing.assert_array_equal(b.visible, a.visible)
            np.testing.assert_allclose(b.box, a.box, atol=1e-3)
            assert b.handedness == a.handedness
            if a.keypoints_3d is None:
                assert b.keypoints_3d is None
            else:
                np.testing.assert_allclose(b.keypoints_3d, a.keypoints_3d, atol=1e-5)
    records = list(iter_records(tmp_path / "labels.json"))
    assert records[0].width == 80 and records[0].height == 64 and records[0].image_path == tmp_path / "images/0.png"


@pytest.mark.skipif(not REAL_VAL.is_file(), reason="shared real_val data not present")
def test_reads_the_real_val_file_as_it_is():
    samples = read_labels(REAL_VAL)
    assert len(samples) == 12
    raw = json.loads(REAL_VAL.read_text())
    for s, rec in zip(samples, raw):
        assert s.image.ndim == 3 and s.image.shape[2] == 3
        assert len(s.hands) == len(rec["hands"])
        np.testing.assert_allclose(s.hands[0].keypoints, np.array(rec["hands"][0]["keypoints"])[:, :2], atol=1e-4)
        assert s.hands[0].handedness == "unknown" and s.hands[0].keypoints_3d is None


def test_malformed_records_name_the_file_and_record(tmp_path):
    good = {"image": "a.png", "hands": [{"keypoints": [[0, 0, 1]] * 21, "box": [0, 0, 1, 1], "source": "x"}]}
    cases = [
        ({"image": "b.png", "hands": [{"keypoints": [[0, 0, 1]] * 20}]}, "21 rows"),
        ({"hands": []}, "'image'"),
        ({"image": "b.png", "hands": [{"keypoints": [[0, 0, 1]] * 21, "box": [1, 2, 3]}]}, "box"),
        ({"image": "b.png", "hands": [{"keypoints": [[0, 0, 1]] * 21, "handedness": "both"}]}, "handedness"),
        ({"image": "b.png", "hands": "none"}, "list"),
    ]
    path = tmp_path / "labels.json"
    for bad, words in cases:
        path.write_text(json.dumps([good, bad]))
        with pytest.raises(ValueError) as err:
            list(iter_records(path))
        assert str(path) in str(err.value) and "record 1" in str(err.value) and words in str(err.value)
    path.write_text("{not json")
    with pytest.raises(ValueError, match="not valid JSON"):
        read_labels(path)
    with pytest.raises(FileNotFoundError, match="no labels file"):
        read_labels(tmp_path / "nowhere")
