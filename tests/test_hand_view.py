"""Which side of a labelled hand the camera sees (training/hand_view.py)."""

import numpy as np
import pytest

from runtime.hand_side import palm_facing_side, right_from_back
from training.hand_view import BACK, PALM, UNKNOWN_VIEW, hand_view, image_view
from training.sample import HandAnnotation


def right_palm_points() -> np.ndarray:
    """A right hand's palm seen from the front, fingers up: index MCP right of the pinky's."""
    points = np.zeros((21, 2), np.float32)
    points[0], points[5], points[17] = (100, 200), (130, 120), (70, 125)
    return points


def hand(points: np.ndarray, handedness: str) -> HandAnnotation:
    return HandAnnotation(points, np.ones(21, bool), np.array([60, 100, 140, 210], np.float32), handedness)


def test_the_palm_rule_gives_the_side_of_a_palm_facing_the_camera():
    points = right_palm_points()
    assert palm_facing_side(points) == 1 and palm_facing_side(points, mirror=True) == 0
    points[[5, 17]] = points[[17, 5]]
    assert palm_facing_side(points) == 0


def test_handedness_turns_the_mirror_pair_into_palm_or_back():
    points = right_palm_points()
    assert hand_view(hand(points, "right")) == PALM
    assert hand_view(hand(points, "left")) == BACK  # a left hand's back gives the same 2D picture
    assert hand_view(hand(points, "unknown")) == UNKNOWN_VIEW


def test_an_image_counts_as_back_of_hand_when_any_hand_shows_its_back():
    palm, back = hand(right_palm_points(), "right"), hand(right_palm_points(), "left")
    assert image_view([palm, back]) == BACK and image_view([palm]) == PALM
    assert image_view([]) == UNKNOWN_VIEW and image_view([hand(right_palm_points(), "unknown")]) == UNKNOWN_VIEW


def test_the_back_output_turns_the_palm_rule_around():
    points = right_palm_points()
    assert right_from_back(points, 0.1) == pytest.approx(0.9) and right_from_back(points, 0.8) == pytest.approx(0.2)
    mirrored = points * [-1, 1]
    assert right_from_back(mirrored, 0.1) == 0.1 and right_from_back(mirrored, 0.8) == 0.8
