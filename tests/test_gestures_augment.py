"""training/gestures augmentation: turned and stretched copies relabelled by the command rule,
hands mixed from other hands' fingers, class weights, and the teacher-matched FastHand hand,
on made-up hands (no ../shared data)."""

import numpy as np
import pytest

from gesture_hands import make_hand, mirrored
from runtime.gesture_features import hand_features
from training.gestures.augment import AugmentSettings, augmented, transform
from training.gestures.command_rule import COMMANDS, command_label
from training.gestures.finger_mix import back_to_frame, mixed_hands, swap_fingers, upright
from training.gestures.label_sets import GestureExamples, joined
from training.gestures.landmarks import match_teacher, no_hand
from training.gestures.train import class_weights

FOUR = ("index", "middle", "ring", "pinky")
THUMB_UP_ANGLE = -np.arctan2(0.45, 0.5)


def examples_of(gesture_set, hands, labels, classes, handedness="Right", label_points=None):
    """GestureExamples of teacher rows, one image each, from (21, 3) hands."""
    count = len(hands)
    points = np.stack([hand[:, :2] for hand in hands]).astype(np.float32)
    return GestureExamples(
        gesture_set, tuple(classes), np.stack([hand_features(hand, handedness) for hand in hands]),
        np.array([classes.index(label) for label in labels], dtype=np.int64), np.array(["train"] * count),
        np.array(["teacher"] * count), np.array([f"src/{i}.jpg" for i in range(count)]), np.array(["src"] * count),
        points, np.array([handedness] * count),
        points.copy() if label_points is None else label_points, {"teacher": {"train": 0, "test": 0}})


@pytest.mark.parametrize("hand", [make_hand(), make_hand((), True, THUMB_UP_ANGLE), make_hand(("index",), False)])
def test_the_command_rule_does_not_depend_on_handedness(hand):
    assert command_label(hand, "Left") == command_label(hand, "Right") == command_label(hand, None)
    assert command_label(mirrored(hand), None) == command_label(hand, None)


def test_a_turned_thumbs_up_is_relabelled_by_the_rule():
    thumbs_up = make_hand((), True, THUMB_UP_ANGLE)
    assert transform(thumbs_up[:, :2], 0.0, np.ones(2)) == pytest.approx(thumbs_up[:, :2])
    upside_down = transform(thumbs_up[:, :2].astype(np.float64), np.pi, np.ones(2))
    assert command_label(upside_down, "Right") == "thumbs down"
    examples = examples_of("commands", [thumbs_up] * 40, ["thumbs up"] * 40, COMMANDS)
    copies = augmented(examples, AugmentSettings(copies=3, stretch=0.0, point_noise=0.0), seed=1)
    names = {COMMANDS[label] for label in copies.labels}
    assert {"thumbs up", "thumbs down", "none"} <= names
    for features, points, label in zip(copies.features, copies.landmarks, copies.labels):
        assert np.allclose(features, hand_features(points, "Right"), atol=1e-5)
        assert COMMANDS[label] == command_label(points, None)


def test_copies_of_copies_are_labelled_from_the_hand_they_show():
    thumbs_up = make_hand((), True, THUMB_UP_ANGLE)
    examples = examples_of("commands", [thumbs_up] * 20, ["thumbs up"] * 20, COMMANDS)
    settings = AugmentSettings(copies=2, stretch=0.0, point_noise=0.0)
    turned = augmented(examples, settings, seed=2, turn=np.pi)
    assert np.allclose(turned.label_points, turned.landmarks, atol=1e-4)
    copies = augmented(turned, settings, seed=3)
    for points, label in zip(copies.landmarks, copies.labels):
        assert COMMANDS[label] == command_label(points, None)


def test_copies_of_a_file_labelled_set_keep_their_label_and_shape():
    hand = make_hand(("index", "middle"), False)
    examples = examples_of("digits", [hand] * 5, ["2"] * 5, [str(d) for d in range(10)])
    examples.label_points[:] = np.nan
    copies = augmented(examples, AugmentSettings(copies=2, rotation=10.0, stretch=0.0, point_noise=0.0), seed=0)
    assert len(copies.labels) == 10 and (copies.labels == 2).all()
    assert np.allclose(copies.features[:, :-2], examples.features[0, :-2], atol=1e-4), "a turn keeps the shape"
    assert not np.allclose(copies.features[:, -2:], examples.features[0, -2:], atol=1e-3), "but not the direction"
    assert len(joined(examples, copies).labels) == 15


def test_swapped_fingers_make_an_i_love_you_from_a_fist_and_an_open_palm():
    fist, palm = make_hand((), False, angle=0.3), make_hand(FOUR, True, angle=-0.5, scale=60.0)
    fist_up, palm_up = upright(hand_features(fist, "Right")), upright(hand_features(palm, "Right"))
    mixed = swap_fingers(fist_up, {"thumb": palm_up, "index": palm_up, "pinky": palm_up})
    assert np.allclose(back_to_frame(fist_up, fist[:, :2], hand_features(fist, "Right")), fist[:, :2], atol=1e-3)
    assert command_label(back_to_frame(mixed, fist[:, :2], hand_features(fist, "Right")), "Right") == "I love you"


def test_mixed_hands_are_labelled_by_the_rule_on_their_own_points():
    hands = [make_hand(FOUR, True), make_hand((), False), make_hand(("index",), False),
             make_hand(("index", "pinky"), True)]
    labels = [command_label(hand, "Right") for hand in hands]
    mixed = mixed_hands(examples_of("commands", hands, labels, COMMANDS), count=60, seed=0)
    assert len(mixed.labels) > 20 and len({int(label) for label in mixed.labels}) >= 4
    for points, label, features in zip(mixed.landmarks, mixed.labels, mixed.features):
        assert COMMANDS[label] == command_label(points, None)
        assert np.allclose(features, hand_features(points, "Right"), atol=1e-4)


def test_class_weights_follow_the_counts():
    weights = class_weights(np.array([0, 0, 0, 1]), 3, 1.0).numpy()
    assert weights == pytest.approx([2.0 / 3.0, 2.0, 1.0])
    assert class_weights(np.array([0, 0, 0, 1]), 3, 0.0).numpy() == pytest.approx([1.0, 1.0, 1.0])


def test_fasthand_is_matched_to_the_teachers_hand():
    teacher = make_hand(origin=(200.0, 300.0))[:, :2]
    other, same = make_hand(origin=(500.0, 300.0)), make_hand(origin=(203.0, 298.0))
    assert match_teacher([other, same], teacher) == 1
    assert match_teacher([other], teacher) is None
    assert match_teacher([], teacher) is None
    assert no_hand(2).shape == (21, 2)
