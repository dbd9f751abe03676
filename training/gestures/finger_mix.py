"""Command hands made from real ones by swapping fingers, for gesture training: a hand's
palm and direction with some fingers taken from another hand of the same pipeline,
labelled by the command rule on the teacher's hands mixed the same way.

    extra = mixed_hands(examples.subset(examples.split == "train"), count=5000, seed=0)

Why: the command labels are the rule's, a function of each finger's state and the hand's
direction, but the sources hold some combinations only a few times (I love you: thumb,
index and pinky extended, middle and ring curled). Each finger moves in the upright, palm-
scaled frame of runtime/gesture_features.py, from its own base joint (the MCP; the thumb's
CMC) to the receiving hand's, so its bends and length in palm units are kept; the mixed
hand goes back to frame pixels by the receiving hand's own turn, scale and mirroring.
"""

from __future__ import annotations

import numpy as np

from runtime.gesture_features import hand_features
from runtime.keypoints import FINGERS, NUM_KEYPOINTS
from training.gestures.command_rule import COMMANDS, command_label
from training.gestures.label_sets import GestureExamples

SWAP_SHARE = 0.5
"""Chance that a finger of the receiving hand is swapped for another hand's."""


def upright(features: np.ndarray) -> np.ndarray:
    """(21, 2) float64 normalised points of one feature vector (FEATURE_SIZE,)."""
    return features[:-2].reshape(NUM_KEYPOINTS, 2).astype(np.float64)


def back_to_frame(points: np.ndarray, hand: np.ndarray, hand_features_row: np.ndarray) -> np.ndarray:
    """(21, 2) upright points placed in the frame the way hand (21, 2 pixels) is, whose
    features are hand_features_row: the affine map from its upright points to its pixels
    (a turn, scale and maybe a mirroring, exact up to rounding) applied to points."""
    source = np.hstack([upright(hand_features_row), np.ones((NUM_KEYPOINTS, 1))])
    mapping, *_ = np.linalg.lstsq(source, hand.astype(np.float64), rcond=None)
    return np.hstack([points, np.ones((NUM_KEYPOINTS, 1))]) @ mapping


def swap_fingers(receiver: np.ndarray, donors: dict[str, np.ndarray]) -> np.ndarray:
    """(21, 2) upright receiver with each named finger's joints past its base joint taken
    from that donor's (21, 2) upright points, moved onto the receiver's base joint."""
    mixed = receiver.copy()
    for finger, donor in donors.items():
        chain = FINGERS[finger]
        base, moved = chain[1], list(chain[2:])
        mixed[moved] = donor[moved] - donor[base] + receiver[base]
    return mixed


def image_rows(examples: GestureExamples) -> list[dict[str, int]]:
    """{pipeline: row} of each image with a teacher row (rows of examples, in image order)."""
    found: dict[str, dict[str, int]] = {}
    for row, (image, pipeline) in enumerate(zip(examples.image, examples.pipeline)):
        found.setdefault(str(image), {})[str(pipeline)] = row
    return [rows for rows in found.values() if "teacher" in rows]


def mixed_hands(examples: GestureExamples, count: int, seed: int) -> GestureExamples:
    """About count mixed hands per pipeline from the command examples (a training split):
    each picks a receiving image and swaps each finger (SWAP_SHARE) for that of a random
    other image, in the teacher's hands and in FastHand's where the images have them;
    mixes the rule cannot call are left out. Rows keep the receiving image's fields but for
    features, labels, landmarks and label_points (the mixed teacher hand)."""
    generator = np.random.default_rng(seed)
    images = image_rows(examples)
    keep, features, labels, points, label_points = [], [], [], [], []
    for _ in range(count if images else 0):
        receiver = images[generator.integers(len(images))]
        donors = {finger: images[generator.integers(len(images))]
                  for finger in FINGERS if generator.random() < SWAP_SHARE}
        mixed = {pipeline: mix_pipeline(examples, receiver, donors, pipeline) for pipeline in receiver}
        label = command_label(mixed["teacher"], None)
        if label is None:
            continue
        for pipeline, hand in mixed.items():
            if hand is not None:
                keep.append(receiver[pipeline])
                features.append(hand_features(hand, examples.handedness[receiver[pipeline]] or None))
                labels.append(COMMANDS.index(label))
                points.append(hand)
                label_points.append(mixed["teacher"])
    return examples.remade(keep, features, labels, points, label_points)


def mix_pipeline(examples: GestureExamples, receiver: dict[str, int], donors: dict[str, dict[str, int]],
                 pipeline: str) -> np.ndarray | None:
    """(21, 2) frame pixels of one pipeline's mixed hand, None when a donor image lacks that pipeline's hand."""
    if any(pipeline not in donor for donor in donors.values()):
        return None
    row = receiver[pipeline]
    mixed = swap_fingers(upright(examples.features[row]),
                         {finger: upright(examples.features[donor[pipeline]]) for finger, donor in donors.items()})
    return back_to_frame(mixed, examples.landmarks[row], examples.features[row])
