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

import math

import numpy as np

LOG_FLOOR = 1e-10
"""Heatmap values are clipped to at least this before the log (network outputs may be <= 0)."""
MAX_OFFSET = 0.5
"""Largest sub-pixel offset: for a single peak the true maximum is within half a pixel of the argmax."""


def _gather(maps: np.ndarray, xs: np.ndarray, ys: np.ndarray, radius: int) -> np.ndarray:
    """(K, 2r+1, 2r+1) windows of maps (K, H, W) centred on (xs, ys), borders replicated."""
    k, height, width = maps.shape
    steps = np.arange(-radius, radius + 1)
    cols = np.minimum(np.maximum(xs[:, None] + steps, 0), width - 1)
    rows = np.minimum(np.maximum(ys[:, None] + steps, 0), height - 1)
    return maps[np.arange(k)[:, None, None], rows[:, :, None], cols[:, None, :]]


def peak_neighbourhoods(maps: np.ndarray, xs: np.ndarray, ys: np.ndarray, blur_sigma: float | None) -> np.ndarray:
    """3x3 values around each peak: (K, 3, 3) float64.

    With blur_sigma (heatmap pixels) the values are those of the map convolved with a
    Gaussian of that sigma, for peaks whose kernel window fits inside the map; peaks
    nearer the border keep raw values, since any border rule would pull them sideways.
    """
    raw = _gather(maps, xs, ys, 1).astype(np.float64)
    if not blur_sigma:
        return raw
    k, height, width = maps.shape
    radius = max(1, math.ceil(3 * blur_sigma))
    kernel = np.exp(-0.5 * (np.arange(-radius, radius + 1) / blur_sigma) ** 2)
    kernel /= kernel.sum()
    shifts = np.zeros((3, 2 * radius + 3))
    for i in range(3):
        shifts[i, i:i + 2 * radius + 1] = kernel
    smoothed = shifts @ _gather(maps, xs, ys, radius + 1).astype(np.float64) @ shifts.T
    margin = radius + 1
    fits = (xs >= margin) & (xs < width - margin) & (ys >= margin) & (ys < height - margin)
    return np.where(fits[:, None, None], smoothed, raw)


def subpixel_offsets(neighbourhoods: np.ndarray, inside_x: np.ndarray, inside_y: np.ndarray) -> np.ndarray:
    """Offsets (K, 2) float64 [dx, dy] from each peak to the maximum of the log of its 3x3 neighbourhood.

    neighbourhoods: (K, 3, 3), rows are y. inside_x / inside_y: (K,) bool, False where the
    peak lies on the map's border along that axis (no offset there). An axis whose
    curvature does not make a maximum gets no offset either.
    """
    log = np.log(np.maximum(neighbourhoods, LOG_FLOOR))
    centre = log[:, 1, 1]
    dx = 0.5 * (log[:, 1, 2] - log[:, 1, 0])
    dy = 0.5 * (log[:, 2, 1] - log[:, 0, 1])
    dxx = log[:, 1, 2] - 2 * centre + log[:, 1, 0]
    dyy = log[:, 2, 1] - 2 * centre + log[:, 0, 1]
    both = inside_x & inside_y
    dxy = np.where(both, 0.25 * (log[:, 2, 2] - log[:, 2, 0] - log[:, 0, 2] + log[:, 0, 0]), 0.0)
    det = dxx * dyy - dxy * dxy
    full = both & (dxx < 0) & (det > 1e-12)
    with np.errstate(divide="ignore", invalid="ignore"):
        ox_full = -(dyy * dx - dxy * dy) / det
        oy_full = -(dxx * dy - dxy * dx) / det
        ox_axis = np.where(inside_x & (dxx < 0), -dx / dxx, 0.0)
        oy_axis = np.where(inside_y & (dyy < 0), -dy / dyy, 0.0)
    offsets = np.stack([np.where(full, ox_full, ox_axis), np.where(full, oy_full, oy_axis)], axis=1)
    offsets[~np.isfinite(offsets)] = 0.0
    return np.minimum(np.maximum(offsets, -MAX_OFFSET), MAX_OFFSET)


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
