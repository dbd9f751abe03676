"""Labelled crops for the hand heads, cut the way the runtime cuts them.

A crop is a box of an image, cropped like runtime/landmarks.py crop_hand (the landmarks
file's crop_scale, 256x256), possibly mirrored, with two labels:

- presence 1 (the box of a labelled hand, jittered as tracking and detection boxes are:
  side scaled by up to POSITIVE_SCALE, centre moved by up to POSITIVE_SHIFT sides) or 0
  (training/negative_crops.py: the box slid off the hand, barely covered by any labelled
  hand's box and mostly inside the image: a track that drifted; or a window of a hand-free
  photo);
- right: 1 for a right hand, 0 for a left one, -1 where unknown or there is no hand. A
  mirrored crop of a right hand shows a left hand, so mirroring half of the positives
  also balances the two classes.

Each hand crop also carries ``palm_rule``, the side its 2D landmarks give if the hand shows
its palm (``palm_facing_side``): the shortcut a handedness head can learn instead of the
hand's appearance, which is right only as often as the data shows palms.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from models.conventions import CROP_SCALE, INPUT_SIZE
from runtime.landmarks import crop_hand
from runtime.hand_side import palm_facing_side
from training.negative_crops import background_window, slid_off
from training.sample import Sample, is_cut

POSITIVE_SCALE = 1.2
POSITIVE_SHIFT = 0.15
UNKNOWN = -1


@dataclass(frozen=True)
class CropLabel:
    """Where to crop and what is there: box (4,) x1, y1, x2, y2 pixels, mirror, presence
    (0 / 1), right (1 right hand, 0 left, UNKNOWN), palm_rule (palm_facing_side of the
    crop's hand, UNKNOWN without one), angle_deg (the crop turned as crop_hand turns it:
    a turned region of the pipeline)."""

    box: np.ndarray
    mirror: bool
    presence: int
    right: int
    palm_rule: int = UNKNOWN
    angle_deg: float = 0.0


def right_label(handedness: str, mirror: bool) -> int:
    """A hand's "left" / "right" / "unknown" -> the right label of its (mirrored) crop."""
    if handedness not in ("left", "right"):
        return UNKNOWN
    return int((handedness == "right") != mirror)


def jittered(box: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """box (4,) with its side scaled by a factor in [1/POSITIVE_SCALE, POSITIVE_SCALE]
    (log-uniform) and its centre moved by up to POSITIVE_SHIFT of its side on each axis."""
    centre, size = (box[:2] + box[2:]) / 2, box[2:] - box[:2]
    size = size * np.exp(rng.uniform(-np.log(POSITIVE_SCALE), np.log(POSITIVE_SCALE)))
    centre = centre + rng.uniform(-POSITIVE_SHIFT, POSITIVE_SHIFT, 2) * size.max()
    return np.concatenate([centre - size / 2, centre + size / 2]).astype(np.float32)


def hand_crops(sample: Sample, rng: np.random.Generator, mirror_share: float = 0.5) -> list[CropLabel]:
    """One positive and (where it fits) one slid-off negative per labelled hand of sample that
    its image does not cut (training/sample.py is_cut)."""
    height, width = sample.image.shape[:2]
    hands = np.array([h.box for h in sample.hands], dtype=np.float32).reshape(-1, 4)
    labels = []
    for hand in sample.hands:
        if not hand.visible.any() or is_cut(hand, width, height):
            continue
        mirror = bool(rng.random() < mirror_share)
        labels.append(CropLabel(jittered(hand.box, rng), mirror, 1, right_label(hand.handedness, mirror),
                                palm_facing_side(hand.keypoints, mirror)))
        negative = slid_off(hand.box, (width, height), hands, rng)
        if negative is not None:
            labels.append(CropLabel(negative, bool(rng.random() < 0.5), 0, UNKNOWN))
    return labels


def background_crops(sample: Sample, rng: np.random.Generator, count: int) -> list[CropLabel]:
    """count random square windows of a hand-free photo (presence 0)."""
    height, width = sample.image.shape[:2]
    return [CropLabel(background_window((width, height), rng), bool(rng.random() < 0.5), 0, UNKNOWN)
            for _ in range(count)]


def crop_pixels(image: np.ndarray, label: CropLabel) -> np.ndarray:
    """The crop of one label: (3, 256, 256) uint8 RGB (the training networks' input order)."""
    crop, _ = crop_hand(image, label.box, INPUT_SIZE, CROP_SCALE, label.angle_deg)
    if label.mirror:
        crop = crop[:, ::-1]
    return np.ascontiguousarray(crop[:, :, ::-1].transpose(2, 0, 1))
