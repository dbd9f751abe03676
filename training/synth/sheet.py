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
        keypoints = (hand.keypoints + 0.5) * scale - 0.5
        box = (hand.box * scale).round().astype(int)
        dot = int(np.clip(max(box[2] - box[0], box[3] - box[1]) / 40, 1, 3))
        cv2.rectangle(out, (box[0], box[1]), (box[2], box[3]), (255, 255, 255), 1)
        cv2.putText(out, hand.handedness[0].upper(), (box[0] + 2, box[1] + 12), cv2.FONT_HERSHEY_SIMPLEX, 0.4,
                    (255, 255, 255), 1, cv2.LINE_AA)
        for finger, chain in FINGERS.items():
            colour = FINGER_COLOURS[finger]
            for parent, child in zip(chain[:-1], chain[1:]):
                start = tuple(np.round(keypoints[parent]).astype(int))
                end = tuple(np.round(keypoints[child]).astype(int))
                cv2.line(out, start, end, colour, 1, cv2.LINE_AA)
            for keypoint in chain[1:]:
                centre = tuple(np.round(keypoints[keypoint]).astype(int))
                if hand.visible[keypoint]:
                    cv2.circle(out, centre, dot, colour, -1, cv2.LINE_AA)
                else:
                    cv2.circle(out, centre, dot + 1, colour, 1, cv2.LINE_AA)
        wrist = tuple(np.round(keypoints[0]).astype(int))
        cv2.circle(out, wrist, dot, (255, 255, 255), -1 if hand.visible[0] else 1, cv2.LINE_AA)
    return out


def contact_sheet(samples: list[Sample], columns: int = 6, tile: int = 256, annotate: bool = True) -> np.ndarray:
    """Grid image (uint8 BGR) of samples (annotated unless annotate is False); each cell
    is tile pixels on its longer side with the first image's aspect ratio."""
    if not samples:
        raise ValueError("contact_sheet needs at least one sample")
    first_height, first_width = samples[0].image.shape[:2]
    if first_width >= first_height:
        cell_width, cell_height = tile, round(tile * first_height / first_width)
    else:
        cell_width, cell_height = round(tile * first_width / first_height), tile
    rows = -(-len(samples) // columns)
    sheet = np.full((rows * cell_height, columns * cell_width, 3), 32, np.uint8)
    for i, sample in enumerate(samples):
        if annotate:
            img = draw_sample(sample, tile)
        else:
            scale = tile / max(sample.image.shape[:2])
            img = cv2.resize(sample.image, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
        img = img[:cell_height, :cell_width]
        row, column = divmod(i, columns)
        top, left = row * cell_height, column * cell_width
        sheet[top : top + img.shape[0], left : left + img.shape[1]] = img
    return sheet
