"""GANeratedHands (Mueller et al. 2018): synthetic hands made realistic by a CycleGAN.

On-disk layout (GANeratedHands_Release)::

    ROOT/data/noObject/0001/0001_color_composed.png     256x256 crop
    ROOT/data/noObject/0001/0001_joint2D.txt            2D keypoints of that crop
    ROOT/data/noObject/0001/0001_joint_pos.txt          3D (root-relative, normalised; unused)
    ROOT/data/withObject/...                            same, hands holding objects

``*_joint2D.txt`` is one line of 42 comma-separated numbers: u0, v0, u1, v1, ... in
pixels of the 256x256 crop, in the order W, T0-T3, I0-I3, M0-M3, R0-R3, L0-L3 (wrist,
then thumb, index, middle, ring, little, each from the base joint to the tip), which is
FastHand's order, so no reordering is needed. ROOT may be the release folder, its
``data/`` folder or any folder below it: every ``*_joint2D.txt`` under it is a sample.
There are no occlusion labels (all keypoints visible) and no per-image handedness.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from training.datasets.base import AnnotationError, HandDataset, keypoint_box, read_image, require_dir
from training.sample import HandAnnotation, Sample

LABEL_SUFFIX = "_joint2D.txt"
IMAGE_SUFFIX = "_color_composed.png"


def read_joint2d(path) -> np.ndarray:
    """(21, 2) float32 keypoints from a GANerated ``*_joint2D.txt`` file."""
    text = Path(path).read_text().strip()
    try:
        values = np.array([float(v) for v in text.replace("\n", ",").split(",") if v.strip()])
    except ValueError:
        raise AnnotationError(path, "line 1", "expected 42 comma-separated numbers") from None
    if values.size != 42:
        raise AnnotationError(path, "line 1", f"expected 42 numbers (21 x u, v), found {values.size}")
    return values.reshape(21, 2).astype(np.float32)


class GANeratedDataset(HandDataset):
    """Every GANerated crop under a folder, one hand each."""

    def __init__(self, root) -> None:
        self.root = require_dir(root, "GANeratedHands folder")
        self.name = f"ganerated:{self.root}"
        self.labels = sorted(self.root.rglob(f"*{LABEL_SUFFIX}"))

    def __len__(self) -> int:
        return len(self.labels)

    def load(self, index: int) -> Sample:
        label = self.labels[index]
        keypoints = read_joint2d(label)
        image = read_image(label.with_name(label.name[: -len(LABEL_SUFFIX)] + IMAGE_SUFFIX))
        visible = np.ones(21, dtype=bool)
        hand = HandAnnotation(keypoints=keypoints, visible=visible,
                              box=keypoint_box(keypoints, visible, (image.shape[1], image.shape[0])))
        return Sample(image=image, hands=[hand], source=f"ganerated:{label.relative_to(self.root)}")
