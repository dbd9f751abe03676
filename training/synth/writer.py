"""Write a synthetic dataset folder (images/ + labels.json + info.json, the format of
training/labels_json.py) with a progress bar."""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

import cv2
import numpy as np
from tqdm import tqdm

from runtime.errors import InputError, OutputError
from training.labels_json import write_labels
from training.sample import Sample

IMAGE_FORMATS = ("jpg", "png")


def prepare_folder(out: str | Path) -> Path:
    """Create out/images and check that it is writable; raises PermissionError /
    NotADirectoryError with advice otherwise."""
    root = Path(out)
    if root.exists() and not root.is_dir():
        raise NotADirectoryError(f"output path {root} is a file; give a folder path")
    try:
        (root / "images").mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise PermissionError(f"cannot create output folder {root} ({err.strerror}); "
                              "choose a folder you can write to") from None
    if not os.access(root / "images", os.W_OK):
        raise PermissionError(f"output folder {root} is not writable; choose a folder you can write to")
    return root


def write_dataset(out: str | Path, samples: Iterable[Sample], count: int, info: dict,
                  image_format: str = "jpg", progress: bool = True) -> Path:
    """Save count samples as out/images/NNNNNN.<image_format> and write the labels.

    info: recorded in info.json (generator, kind, seed, count, config). Returns the
    labels.json path.
    """
    if image_format not in IMAGE_FORMATS:
        raise InputError(f"image_format must be one of {IMAGE_FORMATS}, got {image_format!r}")
    root = prepare_folder(out)
    params = [cv2.IMWRITE_JPEG_QUALITY, 95] if image_format == "jpg" else [cv2.IMWRITE_PNG_COMPRESSION, 1]
    written = []
    for i, sample in enumerate(tqdm(samples, total=count, desc=f"writing {root}", unit="img", disable=not progress)):
        rel = f"images/{i:06d}.{image_format}"
        if not cv2.imwrite(str(root / rel), sample.image, params):
            raise OutputError(f"could not write {root / rel}; is the disk full?")
        # Keep only the image's shape (a zero-stride view) so memory stays flat.
        shape_only = np.broadcast_to(np.zeros((1, 1, 3), np.uint8), sample.image.shape)
        written.append((Sample(shape_only, sample.hands, sample.source), rel))
    return write_labels(root, written, info)
