"""Backgrounds: gradients, smooth colour noise, stripes and checks, shapes, clutter with
skin-coloured distractors, and crops of the caller's own images.

Every generator takes a numpy Generator and returns an H x W x 3 uint8 BGR image.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import cv2
import numpy as np

from runtime.errors import InputError
from runtime.sources import IMAGE_SUFFIXES
from training.synth.appearance import sample_skin


def _colour(rng: np.random.Generator) -> tuple[int, int, int]:
    if rng.random() < 0.3:
        level = int(rng.integers(0, 256))
        return (level, level, level)
    return tuple(int(channel) for channel in rng.integers(0, 256, size=3))


def colourise(field: np.ndarray, palette: np.ndarray) -> np.ndarray:
    """Map a field (H, W) through a palette (K, 3) of BGR colours spread evenly over the
    field's range: float fields in [0, 1] or uint8 fields in [0, 255]. Returns (H, W, 3)
    uint8 (one 3-channel LUT pass)."""
    stops = np.linspace(0.0, 1.0, len(palette))
    lut = np.stack([np.interp(np.arange(256) / 255.0, stops, palette[:, channel]) for channel in range(3)], axis=1)
    lut = np.clip(lut, 0, 255).astype(np.uint8).reshape(256, 1, 3)
    field_u8 = field if field.dtype == np.uint8 else (np.clip(field, 0.0, 1.0) * 255.0).astype(np.uint8)
    return cv2.LUT(cv2.merge([field_u8, field_u8, field_u8]), lut)


def _upscale(image: np.ndarray, height: int, width: int) -> np.ndarray:
    return cv2.resize(image, (width, height), interpolation=cv2.INTER_LINEAR)


SMOOTH_SCALE = 4
"""Smooth backgrounds are made at 1/SMOOTH_SCALE resolution and scaled up."""


def gradient(rng: np.random.Generator, height: int, width: int) -> np.ndarray:
    """Linear or radial blend between two random colours."""
    palette = np.array([_colour(rng), _colour(rng)], np.float32)
    small_height, small_width = max(height // SMOOTH_SCALE, 2), max(width // SMOOTH_SCALE, 2)
    ys = np.linspace(-1, 1, small_height, dtype=np.float32)[:, None]
    xs = np.linspace(-1, 1, small_width, dtype=np.float32)[None, :]
    if rng.random() < 0.6:
        angle = rng.uniform(0, 2 * np.pi)
        blend = (xs * np.cos(angle) + ys * np.sin(angle)) * 0.5 + 0.5
    else:
        centre_x, centre_y = rng.uniform(-1, 1, size=2)
        blend = np.sqrt((xs - centre_x) ** 2 + (ys - centre_y) ** 2) / 2.0
    return _upscale(colourise(blend, palette), height, width)


def _palette(rng: np.random.Generator, count: int) -> np.ndarray:
    """count colours (count, 3) float32 that belong together: one hue family or greys,
    mostly muted, now and then saturated."""
    base = np.array(_colour(rng), np.float32)
    muted = rng.uniform(0.2, 0.8) if rng.random() < 0.8 else 1.0
    grey = base.mean()
    base = grey + (base - grey) * muted
    out = [base]
    for _ in range(count - 1):
        out.append(np.clip(base * rng.uniform(0.4, 1.3) + rng.normal(0, 35, size=3), 0, 255))
    return np.array(out, np.float32)


def smooth_noise(rng: np.random.Generator, height: int, width: int) -> np.ndarray:
    """Low-frequency noise mapped through a small colour palette (walls, foliage,
    out-of-focus rooms), with a little independent colour variation."""
    cells = int(rng.integers(2, 14))
    small_height, small_width = max(height // SMOOTH_SCALE, 2), max(width // SMOOTH_SCALE, 2)
    field = cv2.resize(rng.random((cells, cells)).astype(np.float32), (small_width, small_height),
                       interpolation=cv2.INTER_CUBIC)
    img = colourise(field, _palette(rng, 3))
    tint = rng.normal(0, 12, size=(cells + 1, cells + 1, 3)).astype(np.float32)
    tint = cv2.resize(tint, (small_width, small_height), interpolation=cv2.INTER_LINEAR)
    return _upscale(cv2.add(img, tint, dtype=cv2.CV_8U), height, width)


def pattern(rng: np.random.Generator, height: int, width: int) -> np.ndarray:
    """Stripes, checks or a grid in two colours, rotated at random (fabric, tiles, shelves):
    one period drawn as a small tile, repeated and warped (rotated) onto the image."""
    palette = np.array([_colour(rng), _colour(rng)], np.float32)
    period = int(rng.integers(6, 60))
    tile = np.zeros((2 * period, 2 * period), np.uint8)
    kind = rng.integers(3)
    if kind == 0:
        tile[:, :period] = 255
    elif kind == 1:
        tile[:period, :period] = 255
        tile[period:, period:] = 255
    else:
        line = max(1, period // 8)
        tile[:line, :] = 255
        tile[:, :line] = 255
        tile[period : period + line, :] = 255
        tile[:, period : period + line] = 255
    repeats = -(-(width + height + 4 * period) // (2 * period))
    big = np.tile(tile, (repeats, repeats))
    angle = rng.uniform(0, np.pi)
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    # Image centre -> big tile's centre (plus a random phase), rotated: all lookups stay inside.
    offset = big.shape[0] / 2.0 + rng.uniform(0, 2 * period, size=2) - rotation @ np.array([width / 2.0, height / 2.0])
    warp = np.hstack([rotation, offset[:, None]]).astype(np.float32)
    field = cv2.warpAffine(big, warp, (width, height), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)
    return colourise(field, palette)


def draw_shapes(rng: np.random.Generator, image: np.ndarray, count: int) -> None:
    """Draw count random rectangles, circles, lines and polygons onto image in place."""
    height, width = image.shape[:2]
    extent = max(height, width)
    for _ in range(count):
        colour = _colour(rng)
        kind = rng.integers(4)
        thickness = int(rng.choice([-1, -1, int(rng.integers(1, 8))]))
        if kind == 0:
            start = rng.integers(-extent // 4, extent, size=2)
            end = start + rng.integers(5, extent // 2, size=2)
            cv2.rectangle(image, tuple(int(coord) for coord in start), tuple(int(coord) for coord in end), colour,
                          thickness)
        elif kind == 1:
            centre = rng.integers(0, extent, size=2)
            radius = int(rng.integers(3, extent // 5))
            cv2.circle(image, (int(centre[0]), int(centre[1])), radius, colour, thickness, cv2.LINE_AA)
        elif kind == 2:
            start, end = rng.integers(-extent // 4, extent + extent // 4, size=(2, 2))
            cv2.line(image, tuple(int(coord) for coord in start), tuple(int(coord) for coord in end), colour,
                     max(thickness, 1) * 2, cv2.LINE_AA)
        else:
            centre = rng.integers(0, extent, size=2)
            vertices = (centre + rng.normal(0, extent / 8, size=(int(rng.integers(3, 7)), 2))).astype(np.int32)
            cv2.fillPoly(image, [vertices], colour, cv2.LINE_AA)


def draw_skin_distractors(rng: np.random.Generator, image: np.ndarray, count: int) -> None:
    """Draw count shaded skin-coloured blobs and finger-like capsules (faces, arms,
    wooden objects) onto image in place: hard negatives for a hand detector."""
    height, width = image.shape[:2]
    extent = max(height, width)
    for _ in range(count):
        bgr = (sample_skin(rng) * 255.0).astype(np.float32)
        layer = np.zeros((height, width), np.uint8)
        centre = (int(rng.integers(0, width)), int(rng.integers(0, height)))
        if rng.random() < 0.5:
            axes = (int(rng.integers(4, extent // 4)), int(rng.integers(4, extent // 4)))
            cv2.ellipse(layer, centre, axes, float(rng.uniform(0, 180)), 0, 360, 255, -1, cv2.LINE_AA)
        else:
            length, angle = rng.uniform(10, extent / 3), rng.uniform(0, 2 * np.pi)
            end = (int(centre[0] + length * np.cos(angle)), int(centre[1] + length * np.sin(angle)))
            cv2.line(layer, centre, end, 255, int(rng.integers(4, max(5, extent // 20))), cv2.LINE_AA)
        x, y, box_width, box_height = cv2.boundingRect(layer)
        if box_width == 0 or box_height == 0:
            continue
        alpha = layer[y : y + box_height, x : x + box_width].astype(np.float32) / 255.0
        shade = cv2.GaussianBlur(alpha, (0, 0), max(2.0, extent / 60))
        colour = (0.55 + 0.5 * shade)[:, :, None] * bgr
        region = image[y : y + box_height, x : x + box_width].astype(np.float32)
        alpha3 = alpha[:, :, None]
        blended = region + (colour - region) * alpha3
        image[y : y + box_height, x : x + box_width] = blended.clip(0, 255).astype(np.uint8)


def image_files(folder: str | Path) -> list[Path]:
    """Sorted image files (by suffix) under folder, searched recursively.

    Raises FileNotFoundError / ValueError with advice when the folder is missing or empty.
    """
    root = Path(folder)
    if not root.is_dir():
        raise FileNotFoundError(f"background folder {root} does not exist; "
                                "pass a folder of .jpg/.png images or leave it out")
    files = sorted(path for path in root.rglob("*") if path.suffix.lower() in IMAGE_SUFFIXES)
    if not files:
        raise InputError(f"background folder {root} holds no images ({', '.join(IMAGE_SUFFIXES)}); "
                         "add some or leave the option out")
    return files


@lru_cache(maxsize=64)
def _load(path: str) -> np.ndarray | None:
    return cv2.imread(path, cv2.IMREAD_COLOR)


def image_crop(rng: np.random.Generator, height: int, width: int, files: list[Path]) -> np.ndarray:
    """A random crop of a random image from files, scaled to height x width (flipped at random)."""
    for _ in range(5):
        img = _load(str(files[int(rng.integers(len(files)))]))
        if img is not None and img.shape[0] >= 8 and img.shape[1] >= 8:
            break
    else:
        return smooth_noise(rng, height, width)
    image_height, image_width = img.shape[:2]
    fraction = rng.uniform(0.3, 1.0)
    crop_height = max(8, int(min(image_height, image_width * height / width) * fraction))
    crop_width = max(8, int(crop_height * width / height))
    crop_width, crop_height = min(crop_width, image_width), min(crop_height, image_height)
    y = int(rng.integers(0, image_height - crop_height + 1))
    x = int(rng.integers(0, image_width - crop_width + 1))
    crop = img[y : y + crop_height, x : x + crop_width]
    out = cv2.resize(crop, (width, height), interpolation=cv2.INTER_LINEAR)
    return out[:, ::-1].copy() if rng.random() < 0.5 else out


def sample_background(rng: np.random.Generator, height: int, width: int, files: list[Path] | None = None,
                      distractor_probability: float = 0.35) -> np.ndarray:
    """A background image (H, W, 3) uint8 BGR: a base layer (caller's image crops when
    given, otherwise gradient / noise / pattern), then shapes, clutter and skin-coloured
    distractors at random, sometimes out of focus."""
    if files and rng.random() < 0.75:
        img = image_crop(rng, height, width, files)
    else:
        base = rng.random()
        if base < 0.25:
            img = gradient(rng, height, width)
        elif base < 0.7:
            img = smooth_noise(rng, height, width)
        else:
            img = pattern(rng, height, width)
        if rng.random() < 0.6:
            draw_shapes(rng, img, int(rng.integers(1, 25)))
    if rng.random() < distractor_probability:
        draw_skin_distractors(rng, img, int(rng.integers(1, 4)))
    if rng.random() < 0.3:
        img = cv2.GaussianBlur(img, (0, 0), rng.uniform(0.8, 3.0))
    return img
