"""Where a landmark crop shows no hand: boxes slid off a labelled hand, and windows of
hand-free photos. Both the hand-head training (training/hand_heads) and the joint
landmark training (training/loops/examples.py) cut their presence-0 crops here.

Boxes are (4,) float32 x1, y1, x2, y2 in image pixels.
"""

from __future__ import annotations

import numpy as np

from training.calibrate import inside_fraction

NEGATIVE_SHIFT = (0.8, 1.6)
"""How far a box is slid off its hand, in sides of the box."""
NEGATIVE_MIN_INSIDE = 0.5
"""Least share of a slid box that must lie inside the image."""
NEGATIVE_MAX_COVER = 0.05
"""Most of a negative box a labelled hand's box may cover."""
BACKGROUND_SIDE = (0.1, 0.6)
"""Window sides on hand-free photos, as fractions of the photo's shorter side."""


def covered_fraction(box: np.ndarray, hands: np.ndarray) -> float:
    """The largest share of box (4,) that one of the boxes hands (M, 4) covers (0 for none)."""
    if not len(hands):
        return 0.0
    low, high = np.maximum(box[:2], hands[:, :2]), np.minimum(box[2:], hands[:, 2:])
    inter = np.clip(high - low, 0, None).prod(axis=1)
    return float(inter.max() / max(float(np.prod(box[2:] - box[:2])), 1e-9))


def slid_off(box: np.ndarray, image_size: tuple[int, int], hands: np.ndarray,
             rng: np.random.Generator, tries: int = 8) -> np.ndarray | None:
    """box (4,) slid NEGATIVE_SHIFT sides in a random direction so that it shows no labelled
    hand (hands (M, 4)) and lies mostly in the image (image_size: width, height); None when
    no try succeeds (a crowded image, or a hand that fills it)."""
    size = box[2:] - box[:2]
    for _ in range(tries):
        angle, distance = rng.uniform(0, 2 * np.pi), rng.uniform(*NEGATIVE_SHIFT)
        offset = distance * size.max() * np.array([np.cos(angle), np.sin(angle)])
        moved = (box + np.concatenate([offset, offset])).astype(np.float32)
        if (inside_fraction(moved, image_size) >= NEGATIVE_MIN_INSIDE
                and covered_fraction(moved, hands) < NEGATIVE_MAX_COVER):
            return moved
    return None


def background_window(image_size: tuple[int, int], rng: np.random.Generator) -> np.ndarray:
    """A random square window (4,) of an image of image_size (width, height), its side
    BACKGROUND_SIDE of the shorter side."""
    width, height = image_size
    side = rng.uniform(*BACKGROUND_SIDE) * min(width, height)
    x, y = rng.uniform(0, width - side), rng.uniform(0, height - side)
    return np.array([x, y, x + side, y + side], np.float32)
