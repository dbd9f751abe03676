"""Which side of a labelled hand the camera sees: its palm or its back.

The 2D landmarks alone give a mirror pair (a right palm looks like a left back of the
hand); with the hand's handedness the side follows. Used to balance training draws
(training/datasets/labels.py) and to report PCK per view (training/evaluation/landmarks.py);
the palm rule itself is runtime/hand_side.py's.
"""

from __future__ import annotations

from runtime.hand_side import palm_facing_side
from training.sample import HandAnnotation

PALM, BACK, UNKNOWN_VIEW = "palm", "back", "unknown"
VIEWS = (PALM, BACK, UNKNOWN_VIEW)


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
