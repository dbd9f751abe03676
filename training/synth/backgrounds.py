"""Backgrounds: gradients, smooth colour noise, stripes and checks, shapes, clutter with
skin-coloured distractors, and crops of the caller's own images.

Every generator takes a numpy Generator and returns an H x W x 3 uint8 BGR image.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import cv2
import numpy as np

from runtime.sources import IMAGE_SUFFIXES
from training.synth.appearance import sample_skin


def _colour(rng: np.random.Generator) -> tuple[int, int, int]:
    if rng.random() < 0.3:
        v = int(rng.integers(0, 256))
        return (v, v, v)
    return tuple(int(c) for c in rng.integers(0, 256, size=3))


def colourise(field: np.ndarray, palette: np.ndarray) -> np.ndarray:
    """Map a field (H, W) through a palette (K, 3) of BGR colours spread evenly over the
    field's range: float fields in [0, 1] or uint8 fields in [0, 255]. Returns (H, W, 3)
    uint8 (one 3-channel LUT pass)."""
    stops = np.linspace(0.0, 1.0, len(palette))
    lut = np.stack([np.interp(np.arange(256) / 255.0, stops, palette[:, c]) for c in range(3)], axis=1)
    lut = np.clip(lut, 0, 255).astype(np.uint8).reshape(256, 1, 3)
    f8 = field if field.dtype == np.uint8 else (np.clip(field, 0.0, 1.0) * 255.0).astype(np.uint8)
    return cv2.LUT(cv2.merge([f8, f8, f8]), lut)


def _upscale(image: np.ndarray, height: int, width: int) -> np.ndarray:
    return cv2.resize(image, (width, height), interpolation=cv2.INTER_LINEAR)


SMOOTH_SCALE = 4
"""Smooth backgrounds are made at 1/SMOOTH_SCALE resolution and scaled up."""


def gradient(rng: np.random.Generator, height: int, width: int) -> np.ndarray:
    """Linear or radial blend between two random colours."""
    palette = np.array([_colour(rng), _colour(rng)], np.float32)
    hs, ws = max(height // SMOOTH_SCALE, 2), max(width // SMOOTH_SCALE, 2)
    ys = np.linspace(-1, 1, hs, dtype=np.float32)[:, None]
    xs = np.linspace(-1, 1, ws, dtype=np.float32)[None, :]
    if rng.random() < 0.6:
        a = rng.uniform(0, 2 * np.pi)
        w = (xs * np.cos(a) + ys * np.sin(a)) * 0.5 + 0.5
    else:
        cx, cy = rng.uniform(-1, 1, size=2)
        w = np.sqrt((xs - cx) ** 2 + (ys - cy) ** 2) / 2.0
    return _upscale(colourise(w, palette), height, width)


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
    hs, ws = max(height // SMOOTH_SCALE, 2), max(width // SMOOTH_SCALE, 2)
    field = cv2.resize(rng.random((cells, cells)).astype(np.float32), (ws, hs), interpolation=cv2.INTER_CUBIC)
    img = colourise(field, _palette(rng, 3))
    tint = rng.normal(0, 12, size=(cells + 1, cells + 1, 3)).astype(np.float32)
    tint = cv2.resize(tint, (ws, hs), interpolation=cv2.INTER_LINEAR)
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
    reps = -(-(width + height + 4 * period) // (2 * period))
    big = np.tile(tile, (reps, reps))
    a = rng.uniform(0, np.pi)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    # Image centre -> big tile's centre (plus a random phase), rotated: all lookups stay inside.
    offset = big.shape[0] / 2.0 + rng.uniform(0, 2 * period, size=2) - rot @ np.array([width / 2.0, height / 2.0])
    m = np.hstack([rot, offset[:, None]]).astype(np.float32)
    field = cv2.warpAffine(big, m, (width, height), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)
    return colourise(field, palette)


def draw_shapes(rng: np.random.Generator, image: np.ndarray, count: int) -> None:
    """Draw count random rectangles, circles, lines and polygons onto image in place."""
    h, w = image.shape[:2]
    s = max(h, w)
    for _ in range(count):
        colour = _colour(rng)
        kind = rng.integers(4)
        thick = int(rng.choice([-1, -1, int(rng.integers(1, 8))]))
        if kind == 0:
            p = rng.integers(-s // 4, s, size=2)
            q = p + rng.integers(5, s // 2, size=2)
            cv2.rectangle(image, tuple(int(v) for v in p), tuple(int(v) for v in q), colour, thick)
        elif kind == 1:
            c = rng.integers(0, s, size=2)
            cv2.circle(image, (int(c[0]), int(c[1])), int(rng.integers(3, s // 5)), colour, thick, cv2.LINE_AA)
        elif kind == 2:
            p, q = rng.integers(-s // 4, s + s // 4, size=(2, 2))
            cv2.line(image, tuple(int(v) for v in p), tuple(int(v) for v in q), colour, max(thick, 1) * 2, cv2.LINE_AA)
        else:
            c = rng.integers(0, s, size=2)
            pts = (c + rng.normal(0, s / 8, size=(int(rng.integers(3, 7)), 2))).astype(np.int32)
            cv2.fillPoly(image, [pts], colour, cv2.LINE_AA)


def draw_skin_distractors(rng: np.random.Generator, image: np.ndarray, count: int) -> None:
    """Draw count shaded skin-coloured blobs and finger-like capsules (faces, arms,
    wooden objects) onto image in place: hard negatives for a hand detector."""
    h, w = image.shape[:2]
    s = max(h, w)
    for _ in range(count):
        bgr = (sample_skin(rng) * 255.0).astype(np.float32)
        layer = np.zeros((h, w), np.uint8)
        c = (int(rng.integers(0, w)), int(rng.integers(0, h)))
        if rng.random() < 0.5:
            axes = (int(rng.integers(4, s // 4)), int(rng.integers(4, s // 4)))
            cv2.ellipse(layer, c, axes, float(rng.uniform(0, 180)), 0, 360, 255, -1, cv2.LINE_AA)
        else:
            length, a = rng.uniform(10, s / 3), rng.uniform(0, 2 * np.pi)
            q = (int(c[0] + length * np.cos(a)), int(c[1] + length * np.sin(a)))
            cv2.line(layer, c, q, 255, int(rng.integers(4, max(5, s // 20))), cv2.LINE_AA)
        x, y, bw, bh = cv2.boundingRect(layer)
        if bw == 0 or bh == 0:
            continue
        alpha = layer[y : y + bh, x : x + bw].astype(np.float32) / 255.0
        shade = cv2.GaussianBlur(alpha, (0, 0), max(2.0, s / 60))
        colour = (0.55 + 0.5 * shade)[:, :, None] * bgr
        region = image[y : y + bh, x : x + bw].astype(np.float32)
        a3 = alpha[:, :, None]
        image[y : y + bh, x : x + bw] = (region + (colour - region) * a3).clip(0, 255).astype(np.uint8)


def image_files(folder: str | Path) -> list[Path]:
    """Sorted image files (by suffix) under folder, searched recursively.

    Raises FileNotFoundError / ValueError with advice when the folder is missing or empty.
    """
    root = Path(folder)
    if not root.is_dir():
        raise FileNotFoundError(f"background folder {root} does not exist; "
                                "pass a folder of .jpg/.png images or leave it out")
    files = sorted(p for p in root.rglob("*") if p.suffix.lower() in IMAGE_SUFFIXES)
    if not files:
        raise ValueError(f"background folder {root} holds no images ({', '.join(IMAGE_SUFFIXES)}); "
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
    ih, iw = img.shape[:2]
    frac = rng.uniform(0.3, 1.0)
    ch = max(8, int(min(ih, iw * height / width) * frac))
    cw = max(8, int(ch * width / height))
    cw, ch = min(cw, iw), min(ch, ih)
    y = int(rng.integers(0, ih - ch + 1))
    x = int(rng.integers(0, iw - cw + 1))
    out = cv2.resize(img[y : y + ch, x : x + cw], (width, height), interpolation=cv2.INTER_LINEAR)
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
