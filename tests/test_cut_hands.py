"""Hands the image's edges cut (training/sample.py is_cut): ignore regions for the detector,
never a landmark, paste or hand-head example."""

import cv2
import numpy as np

from training.augment import detector_example
from training.datasets import open_dataset
from training.datasets.base import keypoint_box
from training.datasets.paste import is_scene
from training.hand_heads.crops import hand_crops
from training.labels_json import iter_records, write_labels
from training.loops.examples import LandmarkExamples
from training.sample import WHOLE_HAND_SHARE, HandAnnotation, Sample, inside_image, is_cut, whole_hands


def grid_hand(x1, y1, side, image_size):
    """A hand whose 21 keypoints sit on a 7x3 grid in a square box; keypoints outside the
    image (width, height) are not visible, and the box is the visible part, as distillation
    writes a teacher's hand."""
    xs, ys = np.meshgrid(np.linspace(x1, x1 + side, 7), np.linspace(y1, y1 + side, 3))
    keypoints = np.stack([xs.ravel(), ys.ravel()], axis=1)
    visible = inside_image(keypoints, *image_size)
    return HandAnnotation(keypoints, visible, keypoint_box(keypoints, visible, image_size), "right")


def scene(image_size=(320, 240)):
    """A sample with one whole hand and one that the bottom edge cuts (2 rows of 3 inside)."""
    width, height = image_size
    image = np.random.default_rng(0).integers(0, 255, (height, width, 3), dtype=np.uint8)
    whole = grid_hand(40, 40, 60, image_size)
    cut = grid_hand(200, 180, 80, image_size)
    return Sample(image, [whole, cut], "test")


def test_a_hand_is_cut_below_the_whole_hand_share_of_landmarks_inside():
    sample = scene()
    whole, cut = sample.hands
    assert not is_cut(whole, 320, 240) and is_cut(cut, 320, 240)
    assert inside_image(cut.keypoints, 320, 240).mean() < WHOLE_HAND_SHARE
    assert whole_hands(sample) == [whole]


def test_the_detector_learns_a_cut_hand_as_an_ignore_region_in_every_view():
    sample = scene()
    plain = detector_example(sample, None)
    assert len(plain.boxes) == 1 and len(plain.ignore) == 1
    cut_box = sample.hands[1].box
    # the letterboxed 320x240 frame: scaled by 0.8 and shifted 32 px down, clipped to the frame.
    np.testing.assert_allclose(plain.ignore[0] * 256, [(cut_box[0] + 0.5) * 0.8, (cut_box[1] + 0.5) * 0.8 + 32,
                                                       (cut_box[2] + 0.5) * 0.8, (cut_box[3] + 0.5) * 0.8 + 32], atol=0.01)
    ignored = 0
    for seed in range(20):
        example = detector_example(sample, np.random.default_rng(seed))
        assert len(example.boxes) <= 1
        ignored += len(example.ignore)
    assert ignored >= 10


def test_landmark_examples_and_hand_head_crops_use_only_whole_hands():
    sample = scene()
    cut_only = Sample(sample.image, [sample.hands[1]], "cut only")
    items = LandmarkExamples([cut_only, sample])
    item = items[0]
    np.testing.assert_allclose(item["frame_keypoints"].numpy(), sample.hands[0].keypoints)
    positives = [label for label in hand_crops(sample, np.random.default_rng(0)) if label.presence == 1]
    assert len(positives) == 1


def test_paste_skips_cut_hands_and_scenes_that_hold_them(tmp_path):
    labels, backgrounds = tmp_path / "labels", tmp_path / "bg"
    labels.mkdir(), backgrounds.mkdir()
    sample = scene((640, 480))
    sample.hands = [grid_hand(40, 40, 60, (640, 480)), grid_hand(300, 420, 80, (640, 480))]
    cv2.imwrite(str(labels / "a.png"), sample.image)
    write_labels(labels, [(sample, "a.png")], {})
    for i in range(4):
        cv2.imwrite(str(backgrounds / f"{i}.jpg"), np.zeros((90, 120, 3), np.uint8))
    assert open_dataset(f"paste:{labels}:{backgrounds}:3:0").pairs == [(0, 0)]
    record = next(iter_records(labels))
    assert not is_scene(record)
