"""Constants every network, the exporter and the trainer share (one source of truth).

The ONNX metadata written by ``export/`` is built from these values, and the runtime
reads them back from the metadata, so nothing here is duplicated in ``runtime/``.
"""

from __future__ import annotations

from runtime.crop_framing import CROP_SCALE
from runtime.keypoints import KEYPOINT_NAMES, NUM_KEYPOINTS

INPUT_SIZE = 256
"""Side of the square input of both networks (pixels)."""

HEATMAP_SIZE = 64
"""Side of the landmark heatmaps (pixels); stride 4 of the input."""

HEATMAP_SIGMA = 2.0
"""Gaussian sigma (heatmap pixels) of the training targets."""

COLOR_ORDER = "RGB"
"""Channel order of the network input."""

PIXEL_MEAN = (0.0, 0.0, 0.0)
PIXEL_STD = (255.0, 255.0, 255.0)
"""Input normalisation per channel, in COLOR_ORDER, on 0..255 pixels: (pixel - mean) / std."""

LETTERBOX_ALIGN = "centre"
LETTERBOX_PAD_VALUE = 0
"""How a frame is letterboxed into the detector input (aspect kept, centred, pad 0)."""

BOX_MARGIN = 0.1
"""A hand's box is the box of its keypoints grown by this fraction of its size on each side
(training labels; the runtime's tracking reads it back as the landmarks file's box_margin)."""

BOX_VARIANCES = (0.1, 0.1, 0.2, 0.2)
"""SSD box-encoding variances for (cx, cy, w, h); see models/anchors.py."""

INPUT_NAME = "image"
LANDMARK_OUTPUT = "heatmaps"
PRESENCE_OUTPUT = "presence"
SIDE_OUTPUTS = ("back", "handedness")
"""The second output of a landmarks file whose network has hand heads, after the 1x1
PRESENCE_OUTPUT P(a hand is in the crop): 1x1 P(the camera sees the back of the hand, not
its palm), from which the runtime derives handedness with the landmarks
(runtime/hand_side.py); or, in files whose heads learnt it directly (before 2026-12-24),
1x1 P(it is a right hand) (docs/onnx_contract.md)."""
DETECTOR_OUTPUTS = ("boxes", "scores")

__all__ = [
    "BOX_MARGIN",
    "BOX_VARIANCES",
    "COLOR_ORDER",
    "CROP_SCALE",
    "DETECTOR_OUTPUTS",
    "PRESENCE_OUTPUT",
    "SIDE_OUTPUTS",
    "HEATMAP_SIGMA",
    "HEATMAP_SIZE",
    "INPUT_NAME",
    "INPUT_SIZE",
    "KEYPOINT_NAMES",
    "LANDMARK_OUTPUT",
    "LETTERBOX_ALIGN",
    "LETTERBOX_PAD_VALUE",
    "NUM_KEYPOINTS",
    "PIXEL_MEAN",
    "PIXEL_STD",
]
