"""Checking and converting the frames that enter the runtime.

The runtime works on HxWx3 uint8 BGR frames (as OpenCV gives them). Grayscale (HxW or
HxWx1) and BGRA (HxWx4) frames are converted, with a note saying so; anything else
raises FrameFormatError with a message saying what was wrong.
"""

from __future__ import annotations

import cv2
import numpy as np

from runtime.errors import FrameFormatError

EXPECTED = "an HxWx3 uint8 BGR image (grayscale HxW / HxWx1 and BGRA HxWx4 are converted)"


def as_bgr_frame(frame) -> tuple[np.ndarray, str | None]:
    """Return (HxWx3 uint8 C-contiguous BGR frame, note or None) for an input frame.

    The note describes a conversion that took place (grayscale or BGRA to BGR).
    Raises FrameFormatError for None, non-arrays, empty arrays, dtypes other than
    uint8 and channel counts other than 1, 3 and 4.
    """
    if frame is None:
        raise FrameFormatError(f"frame is None (the source returned no image); expected {EXPECTED}")
    if not isinstance(frame, np.ndarray):
        raise FrameFormatError(f"frame is a {type(frame).__name__}, expected a numpy array: {EXPECTED}")
    if frame.size == 0:
        raise FrameFormatError(f"frame is empty (shape {frame.shape}); expected {EXPECTED}")
    if frame.dtype != np.uint8:
        raise FrameFormatError(f"frame dtype is {frame.dtype}, expected uint8 (0..255); "
                               "convert it first, e.g. np.clip(frame * 255, 0, 255).astype(np.uint8) for 0..1 floats")
    if frame.ndim == 2 or (frame.ndim == 3 and frame.shape[2] == 1):
        gray = np.ascontiguousarray(frame.reshape(frame.shape[0], frame.shape[1]))
        return cv2.cvtColor(gray, cv2.COLOR_GRAY2BGR), "grayscale frame converted to BGR"
    if frame.ndim == 3 and frame.shape[2] == 4:
        return cv2.cvtColor(np.ascontiguousarray(frame), cv2.COLOR_BGRA2BGR), "BGRA frame converted to BGR (alpha dropped)"
    if frame.ndim == 3 and frame.shape[2] == 3:
        return np.ascontiguousarray(frame), None
    raise FrameFormatError(f"frame has shape {frame.shape}; expected {EXPECTED}")
