"""Crop geometry shared by the runtime and the data engine.

Coordinate convention (used everywhere in FastHand): coordinates are continuous
pixels, x to the right and y down, and the centre of pixel (row i, column j) lies at
(x=j, y=i). Pixel j therefore covers [j - 0.5, j + 0.5]. This is OpenCV's convention
for ``cv2.warpAffine``, so an affine matrix built here can be passed to it directly.

A hand box (x1, y1, x2, y2) is framed for the landmark network as a square of side
``CROP_SCALE * max(box width, box height)`` centred on the box centre. That square
(optionally rotated) maps onto the crop so that its outer edges land on the outer
edges of the crop's border pixels. The heatmap is the crop downsampled by
``crop_size / heatmap_size``: heatmap pixel h covers crop pixels [s*h, s*h + s - 1],
so its centre lies at crop coordinate s*h + (s - 1) / 2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

CROP_SCALE = 1.5
"""Side of the landmark crop divided by the larger side of the hand box."""


@dataclass(frozen=True)
class CropRegion:
    """A square region of a frame: centre (cx, cy), side length and rotation.

    angle_deg rotates the region counter-clockwise on screen; the crop is then
    upright with respect to the region (a hand tilted by +angle appears upright).
    """

    cx: float
    cy: float
    side: float
    angle_deg: float = 0.0


def region_from_box(box, scale: float = CROP_SCALE, angle_deg: float = 0.0) -> CropRegion:
    """Square crop region around a hand box.

    box: (x1, y1, x2, y2) in frame pixels. Returns a CropRegion whose side is
    ``scale * max(x2 - x1, y2 - y1)`` (at least 1 pixel).
    """
    x1, y1, x2, y2 = (float(v) for v in box)
    side = max(x2 - x1, y2 - y1, 1.0) * scale
    return CropRegion((x1 + x2) / 2.0, (y1 + y2) / 2.0, side, angle_deg)


def frame_to_crop_matrix(region: CropRegion, crop_size: int) -> np.ndarray:
    """Affine matrix that maps frame coordinates to crop coordinates.

    Returns a 2x3 float64 array M with [u, v] = M @ [x, y, 1], usable as
    ``cv2.warpAffine(frame, M, (crop_size, crop_size))``.
    """
    k = crop_size / region.side
    theta = np.deg2rad(region.angle_deg)
    c, s = np.cos(theta) * k, np.sin(theta) * k
    # Rotate about the region centre by +angle (counter-clockwise on screen, y down),
    # scale, then move the centre to the crop centre.
    rot = np.array([[c, -s], [s, c]])
    centre_crop = (crop_size - 1) / 2.0
    offset = np.array([centre_crop, centre_crop]) - rot @ np.array([region.cx, region.cy])
    return np.hstack([rot, offset[:, None]])


def hand_rotation(wrist, finger) -> float:
    """Rotation (radians in [-pi, pi)) that makes the wrist -> finger direction point up: the
    rotation of a crop whose matrix rotates frame axes by [[c, s], [-s, c]] (MediaPipe's
    convention; a CropRegion's angle_deg is minus it in degrees)."""
    angle = math.pi / 2 - math.atan2(-(float(finger[1]) - float(wrist[1])), float(finger[0]) - float(wrist[0]))
    return (angle + math.pi) % (2 * math.pi) - math.pi


def landmarks_rotation(landmarks) -> float:
    """hand_rotation of 21 landmarks (21, 2+) frame pixels: from the wrist towards the middle of
    the middle-finger MCP and the midpoint of the index and ring MCPs, as MediaPipe turns its crops."""
    points = np.asarray(landmarks, dtype=np.float64)[:, :2]
    return hand_rotation(points[0], ((points[5] + points[13]) / 2 + points[9]) / 2)


def turned_bounding_box(points, rotation: float) -> tuple[np.ndarray, np.ndarray]:
    """The bounding box of points (N, 2+) frame pixels along axes turned by rotation (radians,
    hand_rotation's convention): (centre (2,) in frame pixels, (width, height) along the
    turned axes), float64. The tracking crops of both pipelines are framed from it."""
    c, s = math.cos(rotation), math.sin(rotation)
    to_turned = np.array([[c, s], [-s, c]])
    local = np.asarray(points, dtype=np.float64)[:, :2] @ to_turned.T
    lo, hi = local.min(axis=0), local.max(axis=0)
    return ((lo + hi) / 2) @ to_turned, hi - lo


def invert_affine(matrix: np.ndarray) -> np.ndarray:
    """Inverse of a 2x3 affine matrix [A | t] (float64 2x3): [A^-1 | -A^-1 t]."""
    (a, b, tx), (c, d, ty) = np.asarray(matrix, dtype=np.float64)
    det = a * d - b * c
    if det == 0.0:
        raise np.linalg.LinAlgError("the affine matrix is singular")
    inverse = np.array([[d, -b], [-c, a]]) / det
    return np.hstack([inverse, -(inverse @ np.array([tx, ty]))[:, None]])


def apply_affine(matrix: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a 2x3 affine matrix to points of shape (..., 2); returns the same shape."""
    pts = np.asarray(points, dtype=np.float64)
    return pts @ matrix[:, :2].T + matrix[:, 2]


def heatmap_to_crop(points: np.ndarray, crop_size: int, heatmap_size: int) -> np.ndarray:
    """Heatmap pixel coordinates (..., 2) to crop pixel coordinates (same shape)."""
    stride = crop_size / heatmap_size
    return np.asarray(points, dtype=np.float64) * stride + (stride - 1) / 2.0


def crop_to_heatmap(points: np.ndarray, crop_size: int, heatmap_size: int) -> np.ndarray:
    """Crop pixel coordinates (..., 2) to heatmap pixel coordinates (same shape)."""
    stride = crop_size / heatmap_size
    return (np.asarray(points, dtype=np.float64) - (stride - 1) / 2.0) / stride
