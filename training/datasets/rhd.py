"""Rendered Hand Pose Dataset (RHD, Zimmermann & Brox 2017).

On-disk layout (RHD_published_v2)::

    ROOT/training/anno_training.pickle      ROOT/evaluation/anno_evaluation.pickle
    ROOT/training/color/00000.png ...       ROOT/evaluation/color/00000.png ...

Each pickle is a dict ``{sample_id (int): {"uv_vis": (42, 3), "xyz": (42, 3), "K": (3, 3)}}``:
``uv_vis`` holds u, v in pixels of the 320x320 image and a visibility flag (1 = visible),
``xyz`` the joints in metres in camera coordinates, ``K`` the intrinsics. Rows 0-20 are the
person's left hand, rows 21-41 the right hand, each in RHD's order: 0 wrist, then per finger
(thumb, index, middle, ring, pinky) the tip first and the MCP last (1 thumb tip ... 4 thumb
MCP). The loader reverses each finger into FastHand's order (MCP/CMC first, tip last).

A hand is kept when at least one of its keypoints is visible; its box is the box of its
visible keypoints grown by 10% a side, clipped to the image.
"""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np

from training.datasets.base import AnnotationError, HandDataset, keypoint_box, read_image, require_file
from training.sample import HandAnnotation, Sample

RHD_TO_FASTHAND = np.array([0] + [1 + 4 * finger + (3 - j) for finger in range(5) for j in range(4)])
"""FastHand index k takes RHD joint RHD_TO_FASTHAND[k] (of one hand's 21 rows)."""

SPLITS = ("training", "evaluation")


class RHDDataset(HandDataset):
    """RHD samples of one split: each image with its left and/or right hand."""

    def __init__(self, root, split: str = "training") -> None:
        if split not in SPLITS:
            raise ValueError(f"RHD split must be one of {SPLITS}, got {split!r}")
        self.root = Path(root)
        self.split = split
        self.name = f"rhd:{split}"
        self.anno_path = require_file(self.root / split / f"anno_{split}.pickle", "RHD annotation pickle")
        with open(self.anno_path, "rb") as f:
            annotations = pickle.load(f, encoding="latin1")  # the release was pickled by Python 2
        if not isinstance(annotations, dict):
            raise AnnotationError(self.anno_path, "-",
                                  f"expected a dict of sample id -> record, got {type(annotations).__name__}")
        self.ids = sorted(annotations)
        self.records = [self._parse(sample_id, annotations[sample_id]) for sample_id in self.ids]

    def _parse(self, sample_id, record) -> tuple[np.ndarray, np.ndarray]:
        """(42, 3) float32 uv_vis and (42, 3) float32 xyz of one record, checked."""
        arrays = []
        for key in ("uv_vis", "xyz"):
            try:
                array = np.asarray(record[key], dtype=np.float32)
            except (KeyError, TypeError, ValueError) as exc:
                raise AnnotationError(self.anno_path, sample_id, f"needs {key!r} of shape (42, 3) ({exc!r})") from None
            if array.shape != (42, 3):
                raise AnnotationError(self.anno_path, sample_id, f"{key!r} has shape {array.shape}, expected (42, 3)")
            arrays.append(array)
        return arrays[0], arrays[1]

    def __len__(self) -> int:
        return len(self.ids)

    def load(self, index: int) -> Sample:
        sample_id = self.ids[index]
        image = read_image(self.root / self.split / "color" / f"{sample_id:05d}.png")
        size = (image.shape[1], image.shape[0])
        hands = []
        for handedness, rows in (("left", slice(0, 21)), ("right", slice(21, 42))):
            uv_vis = self.records[index][0][rows][RHD_TO_FASTHAND]
            xyz = self.records[index][1][rows][RHD_TO_FASTHAND]
            visible = uv_vis[:, 2] > 0.5
            if not visible.any():
                continue
            hands.append(HandAnnotation(
                keypoints=uv_vis[:, :2], visible=visible,
                box=keypoint_box(uv_vis[:, :2], visible, size), handedness=handedness, keypoints_3d=xyz))
        return Sample(image=image, hands=hands, source=f"{self.name}/{sample_id:05d}")
