"""Natural inputs for the parity check: crops of real photos, or a procedural scene.

Parity on random noise hides problems (saturated activations, wrong normalisation), so
the exporter compares PyTorch and ONNX on real photos from the shared data folder and
falls back to a smooth, textured procedural image where that folder is absent.
All returned arrays are network inputs: float32 (1, 3, 256, 256), RGB, normalised
with models/conventions.py.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from models import conventions
from runtime.sources import IMAGE_SUFFIXES

DEFAULT_PHOTO_DIR = Path(__file__).resolve().parent.parent.parent / "shared" / "data" / "real_unlabelled"
"""The shared real photos (../shared/data/real_unlabelled from the repository root)."""


def photo_paths(folder: Path, count: int, half: int = 0) -> list[Path]:
    """Up to ``count`` photo files of ``folder`` (recursively), spread over its sorted list.

    half 0 draws from the even-numbered files, half 1 from the odd-numbered ones, so
    two calls with different halves never share a photo (calibration vs evaluation).
    """
    if not folder.is_dir():
        return []
    paths = sorted(p for p in folder.rglob("*") if p.suffix.lower() in IMAGE_SUFFIXES)[half::2]
    if not paths:
        return []
    picks = np.linspace(0, len(paths) - 1, num=min(count, len(paths))).round().astype(int)
    return [paths[i] for i in picks]


def procedural_image(seed: int, size: int = conventions.INPUT_SIZE) -> np.ndarray:
    """A natural-looking synthetic scene: smooth colour gradients, soft blobs and fine
    texture. Returns (size, size, 3) uint8 BGR."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:size, 0:size].astype(np.float32) / size
    image = np.zeros((size, size, 3), np.float32)
    for c in range(3):
        a, b, d = rng.uniform(-1, 1, 3)
        image[..., c] = 128 + 60 * (a * xx + b * yy) + 30 * np.sin(6 * d * xx + 3 * a * yy)
    for _ in range(8):
        centre = tuple(int(v) for v in rng.integers(0, size, 2))
        axes = tuple(int(v) for v in rng.integers(size // 16, size // 3, 2))
        colour = tuple(float(v) for v in rng.uniform(30, 230, 3))
        cv2.ellipse(image, centre, axes, float(rng.uniform(0, 180)), 0, 360, colour, -1, cv2.LINE_AA)
    image = cv2.GaussianBlur(image, (0, 0), 3.0)
    image += rng.normal(0, 6, image.shape).astype(np.float32)
    return np.clip(image, 0, 255).astype(np.uint8)


def square_crop(image: np.ndarray, rng: np.random.Generator, size: int = conventions.INPUT_SIZE) -> np.ndarray:
    """A random square crop (50-100% of the shorter side) resized to size x size.

    image: (H, W, 3) uint8 -> (size, size, 3) uint8.
    """
    h, w = image.shape[:2]
    side = int(min(h, w) * rng.uniform(0.5, 1.0))
    y0 = int(rng.integers(0, h - side + 1))
    x0 = int(rng.integers(0, w - side + 1))
    return cv2.resize(image[y0:y0 + side, x0:x0 + side], (size, size), interpolation=cv2.INTER_AREA)


def letterbox(image: np.ndarray, size: int = conventions.INPUT_SIZE) -> np.ndarray:
    """Fit image (H, W, 3) uint8 into size x size keeping its aspect, centred, padded with
    the contract's pad value. Returns (size, size, 3) uint8."""
    h, w = image.shape[:2]
    scale = size / max(h, w)
    nw, nh = max(1, round(w * scale)), max(1, round(h * scale))
    canvas = np.full((size, size, 3), conventions.LETTERBOX_PAD_VALUE, np.uint8)
    x0, y0 = (size - nw) // 2, (size - nh) // 2
    canvas[y0:y0 + nh, x0:x0 + nw] = cv2.resize(image, (nw, nh), interpolation=cv2.INTER_AREA)
    return canvas


def to_network_input(bgr: np.ndarray) -> np.ndarray:
    """(S, S, 3) uint8 BGR -> (1, 3, S, S) float32 in the models' colour order and normalisation."""
    rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB).astype(np.float32)
    mean = np.asarray(conventions.PIXEL_MEAN, np.float32)
    std = np.asarray(conventions.PIXEL_STD, np.float32)
    return ((rgb - mean) / std).transpose(2, 0, 1)[None].copy()


def parity_inputs(kind: str, count: int, folder: Path = DEFAULT_PHOTO_DIR,
                  seed: int = 0, half: int = 0) -> tuple[list[np.ndarray], str]:
    """``count`` network inputs for ``kind`` ("landmarks": square crops, "detector":
    letterboxed frames), each (1, 3, 256, 256) float32 normalised RGB, and a description
    of where they came from. ``half`` as in photo_paths; procedural images then use seeds
    offset by 1000 * half."""
    rng = np.random.default_rng(seed)
    photos = [cv2.imread(str(p), cv2.IMREAD_COLOR) for p in photo_paths(folder, count, half)]
    photos = [p for p in photos if p is not None]
    if photos:
        source = f"{len(photos)} real photos from {folder}"
    else:
        photos = [procedural_image(seed + 1000 * half + i) for i in range(count)]
        source = f"{count} procedural images (no photos in {folder})"
    framed = [square_crop(p, rng) if kind == "landmarks" else letterbox(p) for p in photos]
    return [to_network_input(f) for f in framed], source
