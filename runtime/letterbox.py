"""Letterboxing a frame into the detector's square input and mapping boxes back.

The frame is resized with its aspect ratio kept so that it fits the input, centred,
and the rest is filled with the pad value. With OpenCV's pixel-centre convention
(runtime/crop_framing.py) a frame point x maps to input point
``u = (x + 0.5) * scale_x - 0.5 + pad_x`` (same for y), where scale_x is the resized
width over the frame width. The detector's normalised box coordinates b in [0, 1]
run from the input's left/top edge (0) to its right/bottom edge (1): u = b * size - 0.5.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

AREA_SHRINK = 3
"""A last resize that shrinks more than this factor uses INTER_AREA (no aliasing), others
INTER_LINEAR (several times faster)."""


def shrink(frame: np.ndarray, width: int, height: int) -> np.ndarray:
    """frame (HxWxC uint8) resized to width x height without aliasing, fast.

    While the image has even sides and is at least twice the target on both, it is halved
    with INTER_AREA (OpenCV's exact 2x2 mean, a fast path: with the pixel-centre convention a
    halving maps x to (x + 0.5) / 2 - 0.5, so the geometry stays that of one resize); the
    last step is one resize to the target, INTER_AREA when it still shrinks more than
    AREA_SHRINK, else INTER_LINEAR. A 1920x1080 frame thus becomes 256x144 through 960x540
    and 480x270, about 6x less CPU than one INTER_AREA resize (benchmarks/fps.py --resize).
    """
    image = frame
    rows, cols = image.shape[:2]
    while rows % 2 == 0 and cols % 2 == 0 and cols >= 2 * width and rows >= 2 * height:
        image = cv2.resize(image, (cols // 2, rows // 2), interpolation=cv2.INTER_AREA)
        rows, cols = image.shape[:2]
    if (cols, rows) == (width, height):
        return image
    strong = width * AREA_SHRINK < cols
    return cv2.resize(image, (width, height), interpolation=cv2.INTER_AREA if strong else cv2.INTER_LINEAR)


@dataclass(frozen=True)
class Letterbox:
    """Geometry of one letterbox: frame (width, height) placed at (pad_x, pad_y) with size (new_w, new_h)."""

    frame_w: int
    frame_h: int
    input_w: int
    input_h: int
    new_w: int
    new_h: int
    pad_x: int
    pad_y: int

    @property
    def scale_x(self) -> float:
        return self.new_w / self.frame_w

    @property
    def scale_y(self) -> float:
        return self.new_h / self.frame_h


def fit_letterbox(frame_w: int, frame_h: int, input_w: int, input_h: int) -> Letterbox:
    """Letterbox geometry that fits a frame_w x frame_h frame into input_w x input_h, centred."""
    scale = min(input_w / frame_w, input_h / frame_h)
    new_w = min(input_w, max(1, round(frame_w * scale)))
    new_h = min(input_h, max(1, round(frame_h * scale)))
    return Letterbox(frame_w, frame_h, input_w, input_h, new_w, new_h,
                     (input_w - new_w) // 2, (input_h - new_h) // 2)


class Letterboxer:
    """Letterboxes frames into a reused input_h x input_w x 3 uint8 canvas."""

    def __init__(self, input_w: int, input_h: int, pad_value: float = 0.0) -> None:
        self.input_w, self.input_h = input_w, input_h
        self.pad_value = int(round(pad_value))
        self._canvas = np.full((input_h, input_w, 3), self.pad_value, dtype=np.uint8)
        self._last: Letterbox | None = None

    def __call__(self, frame: np.ndarray) -> tuple[np.ndarray, Letterbox]:
        """frame: HxWx3 uint8 -> (input_h x input_w x 3 uint8 canvas, Letterbox)."""
        height, width = frame.shape[:2]
        box = fit_letterbox(width, height, self.input_w, self.input_h)
        if box != self._last:
            self._canvas[:] = self.pad_value
            self._last = box
        self._canvas[box.pad_y:box.pad_y + box.new_h, box.pad_x:box.pad_x + box.new_w] = shrink(frame, box.new_w,
                                                                                                 box.new_h)
        return self._canvas, box


def frame_to_input(points: np.ndarray, box: Letterbox) -> np.ndarray:
    """Frame pixel coordinates (..., 2) -> input pixel coordinates (..., 2), float64."""
    pts = np.asarray(points, dtype=np.float64)
    scale = np.array([box.scale_x, box.scale_y])
    return (pts + 0.5) * scale - 0.5 + np.array([box.pad_x, box.pad_y])


def input_to_frame(points: np.ndarray, box: Letterbox) -> np.ndarray:
    """Input pixel coordinates (..., 2) -> frame pixel coordinates (..., 2), float64."""
    pts = np.asarray(points, dtype=np.float64)
    scale = np.array([box.scale_x, box.scale_y])
    return (pts + 0.5 - np.array([box.pad_x, box.pad_y])) / scale - 0.5


def normalized_boxes_to_frame(boxes: np.ndarray, box: Letterbox) -> np.ndarray:
    """Detector boxes (N, 4) x1y1x2y2 in [0, 1] of the input -> (N, 4) float32 frame pixels.

    Corners are sorted (x1 <= x2, y1 <= y2) and clipped to the frame's edges
    [-0.5, W - 0.5] x [-0.5, H - 0.5].
    """
    b = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    size = np.array([box.input_w, box.input_h])
    corners = b.reshape(-1, 2, 2) * size - 0.5
    frame_pts = input_to_frame(corners, box)
    lo = np.minimum(frame_pts[:, 0], frame_pts[:, 1])
    hi = np.maximum(frame_pts[:, 0], frame_pts[:, 1])
    limit = np.array([box.frame_w - 0.5, box.frame_h - 0.5])
    lo = np.minimum(np.maximum(lo, -0.5), limit)
    hi = np.minimum(np.maximum(hi, -0.5), limit)
    return np.hstack([lo, hi]).astype(np.float32)
