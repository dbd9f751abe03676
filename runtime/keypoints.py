"""The 21 hand landmarks (MediaPipe / COCO-WholeBody order) and the hand skeleton."""

from __future__ import annotations

from enum import IntEnum


class HandLandmark(IntEnum):
    """Index of each landmark in every FastHand array of 21 keypoints."""

    WRIST = 0
    THUMB_CMC = 1
    THUMB_MCP = 2
    THUMB_IP = 3
    THUMB_TIP = 4
    INDEX_MCP = 5
    INDEX_PIP = 6
    INDEX_DIP = 7
    INDEX_TIP = 8
    MIDDLE_MCP = 9
    MIDDLE_PIP = 10
    MIDDLE_DIP = 11
    MIDDLE_TIP = 12
    RING_MCP = 13
    RING_PIP = 14
    RING_DIP = 15
    RING_TIP = 16
    PINKY_MCP = 17
    PINKY_PIP = 18
    PINKY_DIP = 19
    PINKY_TIP = 20


NUM_KEYPOINTS = len(HandLandmark)
KEYPOINT_NAMES = tuple(lm.name.lower() for lm in HandLandmark)

FINGERS = {
    "thumb": (0, 1, 2, 3, 4),
    "index": (0, 5, 6, 7, 8),
    "middle": (0, 9, 10, 11, 12),
    "ring": (0, 13, 14, 15, 16),
    "pinky": (0, 17, 18, 19, 20),
}
"""Each finger as a chain of landmark indices from the wrist to the tip."""

PALM = (5, 9, 13, 17)
"""Knuckles joined across the palm."""


def skeleton_edges() -> list[tuple[int, int]]:
    """Bones of the hand as (parent, child) index pairs: finger chains plus the palm."""
    edges = [(chain[i], chain[i + 1]) for chain in FINGERS.values() for i in range(len(chain) - 1)]
    edges += [(PALM[i], PALM[i + 1]) for i in range(len(PALM) - 1)]
    return edges


FINGERTIPS = tuple(chain[-1] for chain in FINGERS.values())
