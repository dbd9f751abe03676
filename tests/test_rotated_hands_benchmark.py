"""benchmarks/rotated_hands.py: turning labelled images, scoring found hands, the whole command."""

import json
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import rotated_hands  # noqa: E402
from runtime.results import Hand  # noqa: E402
from training.labels_json import write_labels  # noqa: E402
from training.sample import HandAnnotation, Sample  # noqa: E402


def marked_sample() -> Sample:
    """A 200x100 black image with a white dot at each of the hand's 21 keypoints."""
    rng = np.random.default_rng(0)
    keypoints = np.column_stack([rng.uniform(20, 80, 21), rng.uniform(20, 80, 21)]).astype(np.float32)
    image = np.zeros((100, 200, 3), np.uint8)
    for x, y in keypoints.round().astype(int):
        image[y, x] = 255
    hand = HandAnnotation(keypoints=keypoints, visible=np.ones(21, bool),
                          box=np.array([20, 20, 80, 80], np.float32))
    return Sample(image=image, hands=[hand])


@pytest.mark.parametrize("angle", [0.0, 90.0, 135.0, 180.0])
def test_turned_images_keep_the_keypoints_on_their_pixels(angle):
    image, keypoints, visible = rotated_hands.turned(marked_sample(), angle)
    assert visible.all()
    for x, y in keypoints:
        patch = image[int(round(y)) - 1:int(round(y)) + 2, int(round(x)) - 1:int(round(x)) + 2]
        assert patch.max() > 40
    assert (keypoints >= 0).all() and (keypoints[:, 0] < image.shape[1]).all() and (keypoints[:, 1] < image.shape[0]).all()


def test_a_quarter_turn_is_clockwise_on_screen():
    sample = marked_sample()
    image, keypoints, _ = rotated_hands.turned(sample, 90.0)
    right_of = sample.hands[0].keypoints[:, 0] > 50
    # clockwise by 90 degrees: what was right of the centre moves below it
    centre_y = (keypoints[:, 1].min() + keypoints[:, 1].max()) / 2
    assert (keypoints[right_of, 1] > centre_y - 1).mean() > 0.9


def test_shrunk_images_give_the_hand_the_side_asked_for():
    sample = marked_sample()
    keypoints = sample.hands[0].keypoints.astype(np.float64)
    longer = float((keypoints.max(axis=0) - keypoints.min(axis=0)).max())
    scale = rotated_hands.shrink_scale(sample, 30)
    assert scale == pytest.approx(30 / longer)
    image, small = rotated_hands.shrunk(sample.image, keypoints, scale)
    assert float((small.max(axis=0) - small.min(axis=0)).max()) == pytest.approx(30, abs=0.5)
    assert image.shape[:2] == (round(100 * scale), round(200 * scale))
    assert rotated_hands.shrink_scale(sample, rotated_hands.NATIVE) == 1.0
    assert rotated_hands.shrunk(sample.image, keypoints, 1.0)[0] is sample.image
    assert rotated_hands.shrink_scale(sample, 500) is None


def test_hand_sides_are_native_or_at_least_eight_pixels(capsys):
    assert rotated_hands.parse_args(["--data", "x", "--hand-sides", "native,48"]).hand_sides == ["native", 48]
    with pytest.raises(SystemExit):
        rotated_hands.parse_args(["--data", "x", "--hand-sides", "4"])
    assert "'4'" in capsys.readouterr().err


def test_figures_count_misses_as_wrong():
    truth = np.arange(21, dtype=np.float64)[:, None] * np.array([10.0, 5.0])
    hit = Hand(np.array([0, 0, 200, 100], np.float32), 1.0, 1, np.column_stack([truth, np.ones(21)]).astype(np.float32))
    assert rotated_hands.found_hand([hit], truth) is not None
    assert rotated_hands.found_hand([], truth) is None
    figures = rotated_hands.figures([(truth, truth, np.ones(21, bool)), (None, truth, np.ones(21, bool))])
    assert figures == {"hands": 2, "found": 0.5, "pck_found": 1.0, "pck": 0.5}


def test_the_command_compares_every_crop_and_side(exported_models, tmp_path, capsys):
    folder = tmp_path / "labelled"
    (folder / "images").mkdir(parents=True)
    sample = marked_sample()
    cv2.imwrite(str(folder / "images" / "0.png"), sample.image)
    write_labels(folder, [(sample, "images/0.png")], {"generator": "tests"})
    out = tmp_path / "rotated.json"
    code = rotated_hands.main(["--data", f"labels:{folder}", "--angles", "0,90", "--frames", "2",
                               "--hand-sides", "native,40,500", "--exports", str(exported_models),
                               "--json", str(out)])
    assert code == 0
    report = json.loads(out.read_text())
    assert set(report["results"]) == {"box", "rotated"}
    assert set(report["results"]["box"]) == {"native", "40"}          # no hand is 500 px: that side is left out
    assert set(report["results"]["box"]["40"]) == {"0", "90"}
    assert report["results"]["rotated"]["native"]["90"]["hands"] == 1
    assert "| rotated | 40 | mean |" in capsys.readouterr().out


def test_unknown_crops_are_an_argument_error(capsys):
    with pytest.raises(SystemExit):
        rotated_hands.parse_args(["--data", "x", "--crops", "box,sideways"])
    assert "sideways" in capsys.readouterr().err
