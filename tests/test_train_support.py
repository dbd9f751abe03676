"""Shared helpers of the training tests: small in-memory sources and tiny networks.

Holds no tests itself. The toy samples are drawn with OpenCV: a noisy background with
a bright disc on every keypoint, so crops and letterboxes can be checked by content.
"""

from __future__ import annotations

import cv2
import numpy as np

from training.sample import HandAnnotation, Sample

TINY_LANDMARKS = {"stem_channels": 8, "low_channels": 8, "middle_channels": [8, 8, 8],
                  "high_channels": [8, 8], "decoder_channels": [8, 8, 8], "repeats": 1}
"""A LandmarkNet small enough to train a few steps on two CPU cores in seconds."""
TINY_DETECTOR = {"width": 0.25, "last_channels": 32, "extra_channels": [32, 16]}
"""A DetectorNet small enough to train a few steps on two CPU cores in seconds."""


def toy_hand(rng: np.random.Generator, width: int, height: int, handedness: str = "right") -> HandAnnotation:
    """A random hand: 21 keypoints scattered in a box somewhere inside the image."""
    side = rng.uniform(0.2, 0.5) * min(width, height)
    x0 = rng.uniform(0, width - side)
    y0 = rng.uniform(0, height - side)
    keypoints = np.stack([rng.uniform(x0, x0 + side, 21), rng.uniform(y0, y0 + side, 21)], axis=1)
    visible = rng.random(21) > 0.1
    box = [keypoints[:, 0].min(), keypoints[:, 1].min(), keypoints[:, 0].max(), keypoints[:, 1].max()]
    return HandAnnotation(keypoints, visible, box, handedness)


def toy_sample(seed: int, width: int = 160, height: int = 120, hands: int = 1) -> Sample:
    """A noisy image with ``hands`` toy hands, each keypoint drawn as a white disc."""
    rng = np.random.default_rng(seed)
    image = rng.integers(0, 60, size=(height, width, 3), dtype=np.uint8)
    annotations = [toy_hand(rng, width, height) for _ in range(hands)]
    for hand in annotations:
        for x, y in hand.keypoints:
            cv2.circle(image, (int(round(x)), int(round(y))), 2, (255, 255, 255), -1)
    return Sample(image, annotations, source="toy")


class ToySource:
    """``length`` toy samples made on demand (deterministic per index)."""

    def __init__(self, length: int, seed: int = 0, hands: int = 1) -> None:
        self.length, self.seed, self.hands = length, seed, hands

    def __len__(self) -> int:
        return self.length

    def __getitem__(self, index: int) -> Sample:
        if not 0 <= index < self.length:
            raise IndexError(index)
        return toy_sample(self.seed * 100_003 + index, hands=self.hands)
