"""FreiHAND (Zimmermann et al. 2019).

On-disk layout::

    ROOT/training_K.json     list of N 3x3 intrinsics
    ROOT/training_xyz.json   list of N 21x3 joints (metres, camera coordinates)
    ROOT/training/rgb/00000000.jpg ...   224x224, 4 N images
    ROOT/evaluation_K.json, ROOT/evaluation_xyz.json, ROOT/evaluation/rgb/...  (1 x N images)

The training images come in versions (green screen, then three background/colour
variants): image i shows annotation i mod N. The number of versions on disk is detected
from which of the images N, 2N, 3N exist. Keypoints are the joints projected with K; the
joint order is already FastHand's. FreiHAND has no occlusion labels (all keypoints are
marked visible) and only right hands.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from training.datasets.base import (AnnotationError, HandDataset, keypoint_box, progress, project, read_image,
                                    read_json, require_file)
from training.sample import HandAnnotation, Sample

SPLITS = ("training", "evaluation")
MAX_VERSIONS = 4


class FreiHANDDataset(HandDataset):
    """FreiHAND images of one split, one right hand each."""

    def __init__(self, root, split: str = "training") -> None:
        if split not in SPLITS:
            raise ValueError(f"FreiHAND split must be one of {SPLITS}, got {split!r}")
        self.root = Path(root)
        self.split = split
        self.name = f"freihand:{split}"
        self.cameras = self._read_list(f"{split}_K.json", (3, 3))
        self.joints = self._read_list(f"{split}_xyz.json", (21, 3))
        if len(self.cameras) != len(self.joints):
            raise AnnotationError(self.root / f"{split}_K.json", "-",
                                  f"{len(self.cameras)} cameras but {len(self.joints)} joint sets in {split}_xyz.json")
        self.versions = self._count_versions()

    def _read_list(self, filename: str, shape: tuple[int, int]) -> np.ndarray:
        """(N, *shape) float64 array from a JSON list, each entry checked."""
        path = require_file(self.root / filename, "FreiHAND annotation file")
        entries = read_json(path)
        if not isinstance(entries, list):
            raise AnnotationError(path, "-", "expected a JSON list")
        arrays = []
        for i, entry in enumerate(progress(entries, f"reading {filename}")):
            try:
                array = np.asarray(entry, dtype=np.float64)
            except (TypeError, ValueError):
                array = None
            if array is None or array.shape != shape:
                raise AnnotationError(path, i, f"expected a {shape[0]}x{shape[1]} list of numbers")
            arrays.append(array)
        return np.stack(arrays) if arrays else np.zeros((0, *shape))

    def _image_path(self, index: int) -> Path:
        return self.root / self.split / "rgb" / f"{index:08d}.jpg"

    def _count_versions(self) -> int:
        n = len(self.joints)
        versions = 1
        while n and versions < MAX_VERSIONS and self._image_path(versions * n).is_file():
            versions += 1
        return versions

    def __len__(self) -> int:
        return len(self.joints) * self.versions

    def load(self, index: int) -> Sample:
        image = read_image(self._image_path(index))
        record = index % len(self.joints)
        keypoints = project(self.joints[record], self.cameras[record])
        visible = np.ones(21, dtype=bool)
        hand = HandAnnotation(
            keypoints=keypoints, visible=visible,
            box=keypoint_box(keypoints, visible, (image.shape[1], image.shape[0])),
            handedness="right", keypoints_3d=self.joints[record])
        return Sample(image=image, hands=[hand], source=f"{self.name}/{index:08d}")
