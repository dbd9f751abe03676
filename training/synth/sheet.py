"""Contact sheets: a grid of samples with boxes, skeletons and keypoints drawn, for a
person to look at. Visible keypoints are filled dots; hidden ones are hollow rings."""

from __future__ import annotations

import cv2
import numpy as np

from runtime.keypoints import FINGERS
from training.sample import Sample

FINGER_COLOURS = {
    "thumb": (0, 0, 255),
    "index": (0, 200, 255),
    "middle": (0, 220, 0),
    "ring": (255, 160, 0),
    "pinky": (255, 0, 200),
}
"""BGR colour of each finger's bones and keypoints."""


def draw_sample(sample: Sample, tile: int | None = None) -> np.ndarray:
    """A copy of the sample's image (scaled so its longer side is ``tile`` pixels when
    given) with each hand's box, handedness, skeleton and keypoints drawn; H x W x 3
    uint8 BGR like the sample's image."""
    img = sample.image
    scale = 1.0 if tile is None else tile / max(img.shape[:2])
    if scale != 1.0:
        img = cv2.resize(img, (round(img.shape[1] * scale), round(img.shape[0] * scale)), interpolation=cv2.INTER_AREA)
    out = img.copy()
    for hand in sample.hands:
        kp = (hand.keypoints + 0.5) * scale - 0.5
        b = (hand.box * scale).round().astype(int)
        dot = int(np.clip(max(b[2] - b[0], b[3] - b[1]) / 40, 1, 3))
        cv2.rectangle(out, (b[0], b[1]), (b[2], b[3]), (255, 255, 255), 1)
        cv2.putText(out, hand.handedness[0].upper(), (b[0] + 2, b[1] + 12), cv2.FONT_HERSHEY_SIMPLEX, 0.4,
                    (255, 255, 255), 1, cv2.LINE_AA)
        for finger, chain in FINGERS.items():
            colour = FINGER_COLOURS[finger]
            for p, q in zip(chain[:-1], chain[1:]):
                start, end = tuple(np.round(kp[p]).astype(int)), tuple(np.round(kp[q]).astype(int))
                cv2.line(out, start, end, colour, 1, cv2.LINE_AA)
            for k in chain[1:]:
                c = tuple(np.round(kp[k]).astype(int))
                if hand.visible[k]:
                    cv2.circle(out, c, dot, colour, -1, cv2.LINE_AA)
                else:
                    cv2.circle(out, c, dot + 1, colour, 1, cv2.LINE_AA)
        c0 = tuple(np.round(kp[0]).astype(int))
        cv2.circle(out, c0, dot, (255, 255, 255), -1 if hand.visible[0] else 1, cv2.LINE_AA)
    return out


def contact_sheet(samples: list[Sample], columns: int = 6, tile: int = 256, annotate: bool = True) -> np.ndarray:
    """Grid image (uint8 BGR) of samples (annotated unless annotate is False); each cell
    is tile pixels on its longer side with the first image's aspect ratio."""
    if not samples:
        raise ValueError("contact_sheet needs at least one sample")
    h0, w0 = samples[0].image.shape[:2]
    cw, ch = (tile, round(tile * h0 / w0)) if w0 >= h0 else (round(tile * w0 / h0), tile)
    rows = -(-len(samples) // columns)
    sheet = np.full((rows * ch, columns * cw, 3), 32, np.uint8)
    for i, s in enumerate(samples):
        if annotate:
            img = draw_sample(s, tile)
        else:
            k = tile / max(s.image.shape[:2])
            img = cv2.resize(s.image, None, fx=k, fy=k, interpolation=cv2.INTER_AREA)
        img = img[:ch, :cw]
        r, c = divmod(i, columns)
        sheet[r * ch : r * ch + img.shape[0], c * cw : c * cw + img.shape[1]] = img
    return sheet
