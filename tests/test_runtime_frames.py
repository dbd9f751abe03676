"""Frame checks: conversions with a note, clear errors for everything else."""

import numpy as np
import pytest

from runtime.errors import FrameFormatError
from runtime.frame_format import as_bgr_frame


def test_bgr_frames_pass_unchanged():
    frame = np.random.default_rng(0).integers(0, 255, (5, 7, 3), dtype=np.uint8)
    out, note = as_bgr_frame(frame)
    assert note is None and np.array_equal(out, frame)


@pytest.mark.parametrize("shape", [(6, 9), (6, 9, 1)])
def test_grayscale_is_converted_with_a_note(shape):
    frame = np.arange(54, dtype=np.uint8).reshape(shape)
    out, note = as_bgr_frame(frame)
    assert out.shape == (6, 9, 3) and "grayscale" in note
    assert np.array_equal(out[..., 0], frame.reshape(6, 9)) and np.array_equal(out[..., 2], frame.reshape(6, 9))


def test_bgra_drops_alpha_with_a_note():
    frame = np.zeros((4, 4, 4), np.uint8)
    frame[..., 0], frame[..., 3] = 10, 255
    out, note = as_bgr_frame(frame)
    assert out.shape == (4, 4, 3) and "BGRA" in note and (out[..., 0] == 10).all()


def test_non_contiguous_frames_are_made_contiguous():
    frame = np.zeros((10, 20, 3), np.uint8)[:, ::2]
    out, _ = as_bgr_frame(frame)
    assert out.flags.c_contiguous and out.shape == (10, 10, 3)


@pytest.mark.parametrize("frame, fragment", [
    (None, "None"),
    ([[1, 2]], "numpy array"),
    (np.zeros((0, 10, 3), np.uint8), "empty"),
    (np.zeros((4, 4, 3), np.float32), "dtype is float32"),
    (np.zeros((4, 4, 3), np.uint16), "dtype is uint16"),
    (np.zeros((4, 4, 2), np.uint8), r"shape \(4, 4, 2\)"),
    (np.zeros((4, 4, 5), np.uint8), r"shape \(4, 4, 5\)"),
    (np.zeros((2, 4, 4, 3), np.uint8), "shape"),
    (np.zeros(5, np.uint8), "shape"),
])
def test_bad_frames_raise_clear_errors(frame, fragment):
    with pytest.raises(FrameFormatError, match=fragment):
        as_bgr_frame(frame)
