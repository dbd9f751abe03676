"""Drawing: boxes, skeleton, ids, FPS and the warning banner change the right pixels."""

import numpy as np
import pytest

from runtime.drawing import DrawStyle, draw_result
from runtime.results import FrameResult, Hand, Handedness


def _result():
    landmarks = np.zeros((21, 3), np.float32)
    landmarks[:, 0] = np.linspace(120, 220, 21)
    landmarks[:, 1] = np.linspace(100, 200, 21)
    landmarks[:, 2] = 0.9
    return FrameResult(0, [Hand(np.array([100, 80, 240, 220], np.float32), 0.9, 3, landmarks)])


def test_hand_box_skeleton_and_banner_are_drawn():
    image = np.zeros((480, 640, 3), np.uint8)
    draw_result(image, _result(), fps=30.0, warning="RANDOM WEIGHTS")
    style = DrawStyle()
    assert (image[150, 100] == style.box_color).all()
    assert image[150, 170].any(), "a bone of the skeleton passes here"
    assert (image[-3, 630] == style.warning_color).all()
    assert (image[-20:, :200] == 255).any(), "banner text"
    assert image[5:30, 5:120].any(), "FPS text"


def test_low_confidence_points_are_hidden():
    result = _result()
    result.hands[0].landmarks[:, 2] = 0.1
    image = np.zeros((480, 640, 3), np.uint8)
    draw_result(image, result, style=DrawStyle(min_confidence=0.5))
    assert not image[150, 170].any()


def test_handedness_widens_the_label():
    plain, labelled = np.zeros((480, 640, 3), np.uint8), np.zeros((480, 640, 3), np.uint8)
    draw_result(plain, _result())
    result = _result()
    result.hands[0].handedness = Handedness("Right", 0.98)
    draw_result(labelled, result)
    rows = slice(60, 79)                                          # the label above the box's top edge
    plain_end = np.nonzero(plain[rows].any(axis=(0, 2)))[0].max()
    assert np.nonzero(labelled[rows].any(axis=(0, 2)))[0].max() > plain_end + 20


@pytest.mark.parametrize("shape", [(1, 1, 3), (7, 1000, 3), (3000, 4000, 3)])
def test_drawing_on_odd_sizes(shape):
    image = np.zeros(shape, np.uint8)
    out = draw_result(image, _result(), fps=12.0, warning="RANDOM WEIGHTS")
    assert out is image and out.shape == shape
