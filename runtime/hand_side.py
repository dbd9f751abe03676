"""Which hand it is, from the landmarks' 2D layout and which side of the hand the camera sees.

Seen in 2D, a right palm and the back of a left hand are mirror images of one layout: the
landmarks alone leave a mirror pair. The landmark network's ``back`` output tells the side
the camera sees (P(back of the hand), not the palm), and with it the layout gives the hand.
Files whose heads learnt handedness directly (``handedness`` output) skip this step.
"""

from __future__ import annotations

import numpy as np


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


def right_from_back(keypoints: np.ndarray, back: float) -> float:
    """P(a right hand) of a hand with these landmarks ((21, 2+) pixels, y down) whose back
    the camera sees with probability back: the palm-facing side when it shows its palm, the
    other side when it shows its back."""
    return 1.0 - back if palm_facing_side(keypoints) == 1 else back
