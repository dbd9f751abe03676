"""What every dataset loader shares: the lazy dataset base, errors and small helpers.

A loader reads its annotation files when it is opened and each image only when a
sample is asked for (``dataset[i]``), so opening a dataset of 100k images is cheap.
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
from tqdm import tqdm

from models.conventions import BOX_MARGIN
from runtime.boxes import hand_box
from runtime.errors import InputError
from training.sample import Sample

PROGRESS_MIN = 5000
"""Annotation lists at least this long show a progress bar while they are parsed."""


class AnnotationError(InputError, ValueError):
    """A malformed annotation: names the file and the record that is wrong."""

    def __init__(self, path, record, problem: str) -> None:
        super().__init__(f"{path}: record {record}: {problem}")
        self.path = str(path)
        self.record = record


class HandDataset:
    """Base of all loaders: ``len(ds)`` samples, ``ds[i]`` -> Sample (image read lazily).

    Subclasses implement ``__len__`` and ``load(index)`` for 0 <= index < len.
    """

    name = "dataset"

    def __len__(self) -> int:
        raise NotImplementedError

    def load(self, index: int) -> Sample:
        raise NotImplementedError

    def __getitem__(self, index: int) -> Sample:
        n = len(self)
        if not -n <= index < n:
            raise IndexError(f"{self.name}: index {index} out of range for {n} samples")
        return self.load(index % n)

    def __iter__(self):
        return (self[i] for i in range(len(self)))

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r}: {len(self)} samples>"


def read_image(path) -> np.ndarray:
    """Read an image file as H x W x 3 uint8 BGR; raises FileNotFoundError if unreadable."""
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise FileNotFoundError(f"cannot read image {path}: the file is missing or not an image")
    return image


def keypoint_box(keypoints: np.ndarray, visible: np.ndarray, image_size=None,
                 margin: float = BOX_MARGIN) -> np.ndarray:
    """Box around a hand's keypoints: runtime.boxes.hand_box of the visible ones (of all
    when none is visible).

    keypoints: (21, 2) pixels; visible: (21,) bool; image_size: optional (width, height)
    to clip the box to the image. Returns (4,) float32 x1, y1, x2, y2.
    """
    points = np.asarray(keypoints, dtype=np.float64).reshape(-1, 2)
    mask = np.asarray(visible, dtype=bool).reshape(-1)
    return hand_box(points[mask] if mask.any() else points, margin, image_size)


def read_json(path):
    """The parsed content of a JSON file; AnnotationError naming the file when it is not valid JSON."""
    try:
        with open(path) as f:
            return json.load(f)
    except json.JSONDecodeError as exc:
        raise AnnotationError(path, "-", f"not valid JSON ({exc})") from None


def project(xyz: np.ndarray, camera: np.ndarray) -> np.ndarray:
    """Pinhole projection: xyz (N, 3) camera coordinates, camera (3, 3) K -> (N, 2) pixels."""
    uvw = np.asarray(xyz, dtype=np.float64) @ np.asarray(camera, dtype=np.float64).T
    return uvw[:, :2] / uvw[:, 2:3]


def require_file(path, what: str) -> Path:
    """Path of an existing file, or FileNotFoundError saying which file of which dataset is missing."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{what} not found: {path}")
    return path


def require_dir(path, what: str) -> Path:
    """Path of an existing folder, or FileNotFoundError saying what was expected there."""
    path = Path(path)
    if not path.is_dir():
        raise FileNotFoundError(f"{what} not found: {path}")
    return path


def progress(items, desc: str):
    """Iterate ``items`` (a sized collection) with a tqdm bar when it is long."""
    return tqdm(items, desc=desc, unit="record", disable=len(items) < PROGRESS_MIN, leave=False)
