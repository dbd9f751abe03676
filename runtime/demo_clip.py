"""The demo clip shipped in runtime/demo/: a rendered hand sequence and its true labels.

``demo.mp4`` holds the frames (MPEG-4 Part 2, "mp4v": every OpenCV build with FFmpeg
writes and reads it, no GPL encoder needed; 300 frames of 640x480 in under 1 MB).
``labels.npz`` holds what the renderer knew about each frame: the hands' tight boxes,
keypoints, visibility and handedness. ``python -m training.synth.demo_clip`` (or
``make demo-clip``) renders both; the runtime only reads them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

DEMO_DIR = Path(__file__).resolve().parent / "demo"
VIDEO_NAME = "demo.mp4"
LABELS_NAME = "labels.npz"


@dataclass(frozen=True)
class DemoHand:
    """One hand's true labels in a demo frame.

    box: (4,) float32 x1, y1, x2, y2 in pixels; keypoints: (21, 2) float32 x, y in pixels;
    visible: (21,) bool; handedness: "left" or "right" (the person's hand).
    """

    box: np.ndarray
    keypoints: np.ndarray
    visible: np.ndarray
    handedness: str


@dataclass(frozen=True)
class DemoFrame:
    """A demo frame (HxWx3 uint8 BGR) with its hands."""

    image: np.ndarray
    hands: list[DemoHand]


@dataclass(frozen=True)
class DemoLabels:
    """The labels of every clip frame: boxes (N, H, 4), keypoints (N, H, 21, 2) float32,
    visible (N, H, 21) bool, handedness (H,) str for N frames of H hands each."""

    boxes: np.ndarray
    keypoints: np.ndarray
    visible: np.ndarray
    handedness: np.ndarray

    def __len__(self) -> int:
        return len(self.boxes)

    def hands(self, index: int) -> list[DemoHand]:
        """The DemoHand records of frame index."""
        return [DemoHand(self.boxes[index, h], self.keypoints[index, h], self.visible[index, h], str(side))
                for h, side in enumerate(self.handedness)]


def save_labels(path: Path, labels: DemoLabels) -> None:
    """Write labels to path (.npz, compressed)."""
    np.savez_compressed(path, boxes=labels.boxes.astype(np.float32), keypoints=labels.keypoints.astype(np.float32),
                        visible=labels.visible.astype(bool), handedness=labels.handedness.astype(str))


def load_labels(path: Path) -> DemoLabels:
    """Read the labels save_labels wrote; ValueError naming the file when a key is missing."""
    with np.load(path, allow_pickle=False) as data:
        missing = [k for k in ("boxes", "keypoints", "visible", "handedness") if k not in data]
        if missing:
            raise ValueError(f"{path}: not a demo labels file (missing {', '.join(missing)})")
        return DemoLabels(data["boxes"], data["keypoints"], data["visible"], data["handedness"])
