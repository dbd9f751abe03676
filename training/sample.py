"""The one record every dataset source yields: an image and its labelled hands.

Loaders of public datasets, the synthetic data engine and teacher-labelled footage all
produce ``Sample`` objects, so training, evaluation and augmentation never care where
an image came from. Keypoints are in the project's order (runtime/keypoints.py) and in
pixels of ``image`` (pixel-centre convention of runtime/crop_framing.py).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

HANDEDNESS = ("left", "right", "unknown")
WHOLE_HAND_SHARE = 0.8
"""A hand with fewer than this share of its 21 landmarks inside its image is a cut hand
(``is_cut``): the detector learns it as an ignore region, neither hand nor background, and
no landmark, paste or hand-head example is made of it. Teacher labels keep such hands
only when distilled with ``--min-inside`` below this share (training/distill)."""


@dataclass
class HandAnnotation:
    """One labelled hand.

    keypoints: (21, 2) float32, x, y in image pixels.
    visible: (21,) bool, True where the keypoint is labelled and not occluded.
    box: (4,) float32 x1, y1, x2, y2: the hand's tight bounding box in image pixels
        (datasets without boxes use the keypoints' box grown by 10% on each side).
    handedness: "left", "right" or "unknown" (the person's hand, not the image side).
    keypoints_3d: optional (21, 3) float32 camera coordinates in metres.
    """

    keypoints: np.ndarray
    visible: np.ndarray
    box: np.ndarray
    handedness: str = "unknown"
    keypoints_3d: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.keypoints = np.asarray(self.keypoints, dtype=np.float32).reshape(21, 2)
        self.visible = np.asarray(self.visible, dtype=bool).reshape(21)
        self.box = np.asarray(self.box, dtype=np.float32).reshape(4)
        if self.handedness not in HANDEDNESS:
            raise ValueError(f"handedness must be one of {HANDEDNESS}, got {self.handedness!r}")
        if self.keypoints_3d is not None:
            self.keypoints_3d = np.asarray(self.keypoints_3d, dtype=np.float32).reshape(21, 3)


@dataclass
class Sample:
    """An image (H x W x 3 uint8, BGR as OpenCV gives it) with zero or more hands."""

    image: np.ndarray
    hands: list[HandAnnotation] = field(default_factory=list)
    source: str = ""


def inside_image(keypoints: np.ndarray, width: int, height: int) -> np.ndarray:
    """(21,) bool: keypoints (21, 2) within the image's pixel area (edges at -0.5 and size - 0.5)."""
    x, y = keypoints[:, 0], keypoints[:, 1]
    return (x >= -0.5) & (y >= -0.5) & (x <= width - 0.5) & (y <= height - 0.5)


def is_cut(hand: HandAnnotation, width: int, height: int) -> bool:
    """Whether fewer than WHOLE_HAND_SHARE of the hand's landmarks (any hand with (21, 2+)
    ``keypoints`` in pixels) lie inside a width x height image."""
    return float(inside_image(hand.keypoints, width, height).mean()) < WHOLE_HAND_SHARE


def whole_hands(sample: Sample) -> list[HandAnnotation]:
    """The hands of sample that are not cut by its image's edges (is_cut)."""
    height, width = sample.image.shape[:2]
    return [hand for hand in sample.hands if not is_cut(hand, width, height)]
