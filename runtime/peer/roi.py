"""Rotated hand regions of the peer backend (MediaPipe's region scheme).

A region is a square (cx, cy, side) in frame pixels rotated by ``rotation`` radians so
that, cropped upright, the fingers point up. The rotation comes from the wrist -> middle
finger direction: ``rotation = pi/2 - atan2(-(y1 - y0), x1 - x0)`` (y down), 0 for an
upright hand and +pi/2 for a hand pointing to the right (the region is rotated clockwise
on screen). From a palm: the palm box scaled by 2.6 and shifted half a box towards the
fingers; from the previous frame's landmarks (tracking): the box of the palm landmarks in
the rotated frame, scaled by 2.0 and shifted 0.1 towards the fingers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from runtime.crop_framing import hand_rotation, landmarks_rotation, turned_bounding_box
from runtime.tracking import Track


SAME_HAND_IOU = 0.5
"""Two regions that overlap by more than this (region_iou) are one hand: MediaPipe's
association threshold."""
PALM_SCALE, PALM_SHIFT_Y = 2.6, -0.5
LANDMARK_SCALE, LANDMARK_SHIFT_Y = 2.0, -0.1
PALM_LANDMARKS = (0, 1, 2, 3, 5, 6, 9, 10, 13, 14, 17, 18)
"""Landmarks whose box gives the next frame's region (wrist, thumb base, finger bases)."""


@dataclass(frozen=True)
class HandRegion:
    """A square region: centre (cx, cy) and side in frame pixels, rotation in radians."""

    cx: float
    cy: float
    side: float
    rotation: float

    def crop_matrix(self, crop_size: int) -> np.ndarray:
        """2x3 float64 frame -> crop matrix for cv2.warpAffine, MediaPipe's: the region's
        corners land on the crop's corners (0 and crop_size), its centre on crop_size / 2."""
        k = crop_size / self.side
        c, s = math.cos(self.rotation) * k, math.sin(self.rotation) * k
        rotate = np.array([[c, s], [-s, c]])
        offset = np.array([crop_size / 2, crop_size / 2]) - rotate @ np.array([self.cx, self.cy])
        return np.hstack([rotate, offset[:, None]])


def region_iou(a: HandRegion, b: HandRegion) -> float:
    """IoU of two regions as MediaPipe's association compares them: as upright squares
    (rotation ignored)."""
    lo = np.maximum([a.cx - a.side / 2, a.cy - a.side / 2], [b.cx - b.side / 2, b.cy - b.side / 2])
    hi = np.minimum([a.cx + a.side / 2, a.cy + a.side / 2], [b.cx + b.side / 2, b.cy + b.side / 2])
    inter = float(np.prod(np.clip(hi - lo, 0.0, None)))
    union = a.side ** 2 + b.side ** 2 - inter
    return inter / union if union > 0 else 0.0


def transform_region(cx: float, cy: float, width: float, height: float, rotation: float,
                     scale: float, shift_y: float) -> HandRegion:
    """Shift a rotated width x height rectangle by shift_y heights along its own up axis
    (negative = towards the fingers), make it square on its longer side and scale it."""
    dx = -height * shift_y * math.sin(rotation)
    dy = height * shift_y * math.cos(rotation)
    return HandRegion(cx + dx, cy + dy, max(width, height) * scale, rotation)


def region_from_palm(box, keypoints, scale: float = PALM_SCALE, shift_y: float = PALM_SHIFT_Y) -> HandRegion:
    """Hand region of a palm: box (4,) x1y1x2y2 and keypoints (7, 2) in frame pixels."""
    x1, y1, x2, y2 = (float(v) for v in box)
    rotation = hand_rotation(keypoints[0], keypoints[2])
    return transform_region((x1 + x2) / 2, (y1 + y2) / 2, x2 - x1, y2 - y1, rotation, scale, shift_y)


def region_from_landmarks(landmarks, scale: float = LANDMARK_SCALE, shift_y: float = LANDMARK_SHIFT_Y) -> HandRegion:
    """Next frame's hand region from 21 landmarks (21, 2+) in frame pixels.

    Rotation from the wrist towards the middle of the index/ring and middle MCPs; the
    rectangle is the bounding box of PALM_LANDMARKS in the rotated frame.
    """
    points = np.asarray(landmarks, dtype=np.float64)[:, :2]
    rotation = landmarks_rotation(points)
    centre, (width, height) = turned_bounding_box(points[list(PALM_LANDMARKS)], rotation)
    return transform_region(float(centre[0]), float(centre[1]), float(width), float(height), rotation,
                            scale, shift_y)


def associate(tracks: list[Track]) -> list[Track]:
    """MediaPipe's association of regions: in order, each one removes the ones before it that
    it overlaps by region_iou > SAME_HAND_IOU and takes over the id of a removed one that had
    an id. Pass the palms' regions first and the tracked hands' last, so that a tracked hand
    keeps its own region."""
    kept: list[Track] = []
    for track in tracks:
        removed = [t for t in kept if region_iou(t.region, track.region) > SAME_HAND_IOU]
        inherited = [t.track_id for t in removed if t.track_id is not None]
        if track.track_id is None and inherited:
            track = replace(track, track_id=inherited[-1])
        kept = [t for t in kept if t not in removed] + [track]
    return kept


@dataclass(frozen=True)
class MediaPipeRules:
    """The peers' RegionRules (runtime/tracking.py): regions are HandRegions, a palm's from
    region_from_palm, a hand's next one from region_from_landmarks; the palms and the
    followed hands are associated on every frame (associate(), followed hands last); a hand
    below the presence threshold is never reported."""

    report_unsure_detections: bool = False

    def from_detection(self, palm) -> HandRegion:
        return region_from_palm(palm.box, palm.keypoints)

    def from_landmarks(self, landmarks: np.ndarray, frame_size: tuple[int, int]) -> HandRegion:
        return region_from_landmarks(landmarks)

    def merge(self, detected: list[Track], followed: list[Track], max_hands: int) -> list[Track]:
        return associate(detected + followed)

    def is_duplicate(self, region, kept: list) -> bool:
        return False
