"""Which side of a labelled hand the camera sees: its palm or its back.

The 2D landmarks alone give a mirror pair (a right palm looks like a left back of the
hand); with the hand's handedness the side follows. Used to balance training draws
(training/datasets/labels.py) and by the hand heads' shortcut check (training/hand_heads).
"""

from __future__ import annotations

import numpy as np

from training.sample import HandAnnotation

PALM, BACK, UNKNOWN_VIEW = "palm", "back", "unknown"


def palm_facing_side(keypoints: np.ndarray, mirror: bool = False) -> int:
    """1 (right) or 0 (left): the hand whose palm faces the camera with these 2D landmarks
    ((21, 2+) pixels, y down; mirror: of the mirrored crop). A right palm seen from the front
    has its index MCP on the thumb's side, to the right of its pinky MCP seen from the wrist:
    the cross product (index MCP - wrist) x (pinky MCP - wrist) is negative. The back of a
    left hand gives the same 2D picture, so this rule is handedness only for palms."""
    points = np.asarray(keypoints, dtype=np.float64)[:, :2]
    index, pinky = points[5] - points[0], points[17] - points[0]
    right = index[0] * pinky[1] - index[1] * pinky[0] < 0
    return int(right != mirror)


def hand_view(hand: HandAnnotation) -> str:
    """PALM or BACK: the side of ``hand`` the camera sees; UNKNOWN_VIEW without handedness."""
    if hand.handedness not in ("left", "right"):
        return UNKNOWN_VIEW
    return PALM if palm_facing_side(hand.keypoints) == int(hand.handedness == "right") else BACK


def image_view(hands: list[HandAnnotation]) -> str:
    """The view of a labelled image: BACK when any of its hands shows its back, else PALM
    when any shows its palm, else UNKNOWN_VIEW (no hands, or none with handedness)."""
    views = {hand_view(hand) for hand in hands}
    return BACK if BACK in views else PALM if PALM in views else UNKNOWN_VIEW
