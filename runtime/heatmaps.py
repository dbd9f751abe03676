"""Decoding landmark heatmaps: peak, sub-pixel refinement, confidence.

Coordinates are heatmap pixels with the pixel-centre convention of runtime/crop_framing.py
(the centre of heatmap pixel (row i, column j) is (x=j, y=i)). The integer peak is
refined DARK-style: the log of the (optionally Gaussian-smoothed) heatmap is expanded
to second order around the peak and the offset to its maximum, -H^-1 g, is added.
For a Gaussian heatmap the log is exactly quadratic, so the refinement is exact.
Smoothing (DARK's modulation, which makes the fit robust to noisy maps) is evaluated
only on the 3x3 neighbourhood of each peak, which keeps it cheap.
"""

from __future__ import annotations

import functools
import math

import numpy as np

LOG_FLOOR = 1e-10
"""Heatmap values are clipped to at least this before the log (network outputs may be <= 0)."""
MAX_OFFSET = 0.5
"""Largest sub-pixel offset: for a single peak the true maximum is within half a pixel of the argmax."""


@functools.lru_cache(maxsize=16)
def _window_offsets(width: int, radius: int) -> np.ndarray:
    """(2r+1, 2r+1) int64: flat-index steps from a pixel of a map of this width to each
    pixel of the window of this radius around it (rows are y)."""
    steps = np.arange(-radius, radius + 1)
    offsets = steps[:, None] * width + steps[None, :]
    offsets.flags.writeable = False
    return offsets


def _windows(maps: np.ndarray, flat: np.ndarray, radius: int) -> np.ndarray:
    """(K, 2r+1, 2r+1) float64 windows of maps (K, H, W) around the pixels at flat indices
    flat (K,) of maps.reshape(-1). Where a window leaves the map its values are other
    pixels of the maps (finite, but meaningless): callers use only the pixels inside."""
    index = flat[:, None, None] + _window_offsets(maps.shape[2], radius)
    return maps.reshape(-1)[np.minimum(np.maximum(index, 0), maps.size - 1)].astype(np.float64)


def peak_neighbourhoods(maps: np.ndarray, xs: np.ndarray, ys: np.ndarray, blur_sigma: float | None) -> np.ndarray:
    """3x3 values around each peak (xs, ys (K,) int): (K, 3, 3) float64, rows are y.

    Values outside the map are meaningless (subpixel_offsets ignores them: no offset along
    an axis on whose border the peak lies). With blur_sigma (heatmap pixels) the values are
    those of the map convolved with a Gaussian of that sigma, for peaks whose kernel window
    fits inside the map; peaks nearer the border keep raw values, since any border rule
    would pull them sideways.
    """
    k, height, width = maps.shape
    planes = np.arange(k) * (height * width)
    raw = _windows(maps, planes + ys * width + xs, 1)
    margin = max(1, math.ceil(3 * blur_sigma)) + 1 if blur_sigma else 0
    if not blur_sigma or 2 * margin >= min(height, width):
        return raw
    inner_x = np.minimum(np.maximum(xs, margin), width - 1 - margin)
    inner_y = np.minimum(np.maximum(ys, margin), height - 1 - margin)
    rows = _smoothing_rows(blur_sigma, margin - 1)
    smoothed = rows @ _windows(maps, planes + inner_y * width + inner_x, margin) @ rows.T
    fits = (inner_x == xs) & (inner_y == ys)
    return np.where(fits[:, None, None], smoothed, raw)


@functools.lru_cache(maxsize=8)
def _smoothing_rows(blur_sigma: float, radius: int) -> np.ndarray:
    """(3, 2r+3) float64: row i holds the normalised Gaussian kernel of this radius shifted
    by i, so rows @ window @ rows.T is the 3x3 smoothed centre of a (2r+3)-wide window."""
    kernel = np.exp(-0.5 * (np.arange(-radius, radius + 1) / blur_sigma) ** 2)
    kernel /= kernel.sum()
    rows = np.zeros((3, 2 * radius + 3))
    for i in range(3):
        rows[i, i:i + 2 * radius + 1] = kernel
    rows.flags.writeable = False
    return rows


_DERIVATIVES = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.25], [0.0, -0.5, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 0.0, -0.25],
    [-0.5, 0.0, 1.0, 0.0, 0.0], [0.0, 0.0, -2.0, -2.0, 0.0], [0.5, 0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0, -0.25], [0.0, 0.5, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 0.0, 0.25]])
"""Central differences of a 3x3 neighbourhood (rows are y): its (K, 9) flattened values @
this = (K, 5) columns dx, dy, dxx, dyy, dxy."""


def subpixel_offsets(neighbourhoods: np.ndarray, inside_x: np.ndarray, inside_y: np.ndarray) -> np.ndarray:
    """Offsets (K, 2) float64 [dx, dy] from each peak to the maximum of the log of its 3x3 neighbourhood.

    neighbourhoods: (K, 3, 3), rows are y. inside_x / inside_y: (K,) bool, False where the
    peak lies on the map's border along that axis (no offset there). Where the 2x2 Hessian
    makes a maximum the offset is -H^-1 g; otherwise each axis whose curvature makes a
    maximum gets its own 1-D offset, the others none.
    """
    log = np.log(np.maximum(neighbourhoods.reshape(-1, 9), LOG_FLOOR))
    dx, dy, dxx, dyy, dxy = (log @ _DERIVATIVES).T
    full = inside_x & inside_y & (dxx < 0) & (dxx * dyy - dxy * dxy > 1e-12)
    along_x = full | (inside_x & (dxx < 0))
    along_y = full | (inside_y & (dyy < 0))
    dxy = np.where(full, dxy, 0.0)
    dx, dxx = np.where(along_x, dx, 0.0), np.where(along_x, dxx, -1.0)
    dy, dyy = np.where(along_y, dy, 0.0), np.where(along_y, dyy, -1.0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        det = dxx * dyy - dxy * dxy
        offsets = np.stack([dxy * dy - dyy * dx, dxy * dx - dxx * dy], axis=1) / det[:, None]
    offsets[~np.isfinite(offsets)] = 0.0
    return np.clip(offsets, -MAX_OFFSET, MAX_OFFSET, out=offsets)


def decode_heatmaps(heatmaps: np.ndarray, blur_sigma: float | None = None) -> np.ndarray:
    """Landmarks from heatmaps.

    heatmaps: (K, H, W) float32. blur_sigma: Gaussian smoothing (heatmap pixels) applied
    before the sub-pixel fit, None for none. Returns (K, 3) float32 [x, y, confidence]:
    x, y in heatmap pixels, confidence = the peak value clipped to [0, 1].
    """
    maps = np.asarray(heatmaps, dtype=np.float32)
    k, height, width = maps.shape
    flat = maps.reshape(k, -1).argmax(axis=1)
    ys, xs = np.divmod(flat, width)
    neighbourhoods = peak_neighbourhoods(maps, xs, ys, blur_sigma)
    offsets = subpixel_offsets(neighbourhoods, (xs > 0) & (xs < width - 1), (ys > 0) & (ys < height - 1))
    out = np.empty((k, 3), dtype=np.float32)
    out[:, 0] = xs + offsets[:, 0]
    out[:, 1] = ys + offsets[:, 1]
    out[:, 2] = np.minimum(np.maximum(maps.reshape(k, -1)[np.arange(k), flat], 0.0), 1.0)
    return out
