"""Which way a labelled hand points in the image: up, sideways or down.

The direction is that of the wrist -> middle-finger knuckle (MCP) vector: "up" within 45
degrees of the image's up, "down" within 45 degrees of its down, "sideways" otherwise.
Training sources hold mostly upright hands, so the figures per direction
(training/evaluation) show what turning the training inputs (training/augment.py quarter
turns) is for.
"""

from __future__ import annotations

import numpy as np

from runtime.keypoints import KEYPOINT_NAMES
from training.sample import HandAnnotation

UP, SIDEWAYS, DOWN, UNKNOWN_DIRECTION = "up", "sideways", "down", "unknown"
DIRECTIONS = (UP, SIDEWAYS, DOWN, UNKNOWN_DIRECTION)
WRIST, MIDDLE_MCP = KEYPOINT_NAMES.index("wrist"), KEYPOINT_NAMES.index("middle_mcp")
UPRIGHT_DEG = 45.0
"""Largest angle from the image's up (down) at which a hand still points up (down)."""


def hand_direction(hand: HandAnnotation) -> str:
    """UP, SIDEWAYS or DOWN: the direction of the hand's wrist -> middle MCP vector;
    UNKNOWN_DIRECTION when either keypoint is not visible or they coincide."""
    if not (hand.visible[WRIST] and hand.visible[MIDDLE_MCP]):
        return UNKNOWN_DIRECTION
    dx, dy = np.asarray(hand.keypoints[MIDDLE_MCP], np.float64) - np.asarray(hand.keypoints[WRIST], np.float64)
    if dx == 0.0 and dy == 0.0:
        return UNKNOWN_DIRECTION
    from_up = abs(float(np.degrees(np.arctan2(dx, -dy))))  # image y points down
    return UP if from_up <= UPRIGHT_DEG else DOWN if from_up >= 180.0 - UPRIGHT_DEG else SIDEWAYS
