"""Box stabilizer: per-track exponentially weighted average of the last boxes.

The paper's rule: the current box is P_cur = sum_{k=0..n} P_k e^{-k} / sum_{j=0..n} e^{-j}
with k = 0 the current frame's box and n = 6 (a track younger than n + 1 frames
averages the boxes it has). Boxes are matched to tracks by IoU with the track's last
detected box; a detection that overlaps no track by at least ``match_iou`` (its hand
jumped or is new) starts a new track, and a track whose hand is not detected in a
frame ends. So a track never averages two different hands, and track ids are stable
while a hand is followed. A caller that already knows which track a box continues
(HandPipeline's tracking mode, runtime/tracking.py) passes its track id instead.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from runtime.boxes import box_iou

HISTORY = 6
"""n of the paper: previous boxes averaged with the current one."""


@lru_cache(maxsize=64)
def exponential_weights(count: int) -> np.ndarray:
    """Weights e^{-k} / sum_j e^{-j} for k = 0..count-1 (k = 0 newest): (count,) float64, read-only."""
    w = np.exp(-np.arange(count, dtype=np.float64))
    w /= w.sum()
    w.setflags(write=False)
    return w


def smooth_box(history: np.ndarray) -> np.ndarray:
    """history: (m, 4) boxes, newest first -> (4,) float32 weighted average."""
    history = np.asarray(history, dtype=np.float64).reshape(-1, 4)
    return (exponential_weights(len(history)) @ history).astype(np.float32)


def smooth_angle(history) -> float:
    """history: (m,) angles in degrees, newest first -> their weighted circular mean, degrees
    in (-180, 180] (the direction of the weighted sum of unit vectors)."""
    radians = np.deg2rad(np.asarray(history, dtype=np.float64).reshape(-1))
    weights = exponential_weights(len(radians))
    return float(np.rad2deg(np.arctan2(weights @ np.sin(radians), weights @ np.cos(radians))))


@dataclass
class BoxHistory:
    """One followed hand: its id and its last detected boxes and angles, newest first."""

    track_id: int
    boxes: deque = field(default_factory=deque)
    angles: deque = field(default_factory=deque)


@dataclass
class StableBox:
    """A stabilised box: box (4,) float32 smoothed, raw_box (4,) float32 as detected, score,
    track_id, angle: the smoothed crop angle in degrees (0 for boxes given without one)."""

    box: np.ndarray
    raw_box: np.ndarray
    score: float
    track_id: int
    angle: float = 0.0


class BoxStabilizer:
    """Follows hands across frames and smooths their boxes.

    history: previous boxes averaged (n; 0 = no smoothing, tracking only).
    match_iou: least IoU between a detection and a track's last box to continue it.
    """

    def __init__(self, history: int = HISTORY, match_iou: float = 0.3) -> None:
        self.history = history
        self.match_iou = match_iou
        self.tracks: list[BoxHistory] = []
        self._next_id = 1

    def reset(self) -> None:
        """Forget every track (ids keep increasing)."""
        self.tracks = []

    def _match(self, boxes: np.ndarray, track_ids: list) -> dict[int, BoxHistory]:
        """{box index: track}: boxes with a track id continue that track; the others are
        matched greedily by IoU to the remaining tracks."""
        by_id = {t.track_id: t for t in self.tracks}
        claimed = [tid for tid in track_ids if tid is not None]
        if len(set(claimed)) != len(claimed) or not set(claimed) <= set(by_id):
            raise ValueError(f"track ids {claimed} must be distinct ids of live tracks (live: {sorted(by_id)}); "
                             "pass None for a box to match by IoU")
        matches = {i: by_id[tid] for i, tid in enumerate(track_ids) if tid is not None}
        free = [i for i, tid in enumerate(track_ids) if tid is None]
        rest = [t for t in self.tracks if t.track_id not in claimed]
        if not rest or not free:
            return matches
        iou = box_iou(boxes[free], np.stack([t.boxes[0] for t in rest]))
        while True:
            det, trk = np.unravel_index(np.argmax(iou), iou.shape)
            if iou[det, trk] < self.match_iou or iou[det, trk] <= 0:
                return matches
            matches[free[det]] = rest[trk]
            iou[det, :] = -1
            iou[:, trk] = -1

    def update(self, boxes: np.ndarray, scores, track_ids=None, angles=None) -> list[StableBox]:
        """Add one frame's boxes.

        boxes: (N, 4) frame pixels, scores: (N,); track_ids: optional (N,) id of the live
        track each box continues, or None for boxes to match by IoU (all, by default);
        angles: optional (N,) crop angles in degrees (runtime/tracking.py TurnedBox), smoothed
        like the boxes (default 0). Returns N StableBoxes in input order. Tracks without a
        box in this frame end.
        """
        boxes = np.asarray(boxes, dtype=np.float32).reshape(-1, 4)
        track_ids = [None] * len(boxes) if track_ids is None else list(track_ids)
        angles = np.zeros(len(boxes)) if angles is None else np.asarray(angles, dtype=np.float64).reshape(-1)
        if len(track_ids) != len(boxes) or len(angles) != len(boxes):
            raise ValueError(f"update got {len(boxes)} boxes but {len(track_ids)} track ids and {len(angles)} angles")
        matches = self._match(boxes, track_ids)
        tracks, results = [], []
        for i, box in enumerate(boxes):
            if i in matches:
                track = matches[i]
            else:
                track = BoxHistory(self._next_id, deque(maxlen=self.history + 1), deque(maxlen=self.history + 1))
                self._next_id += 1
            track.boxes.appendleft(box.copy())
            track.angles.appendleft(float(angles[i]))
            tracks.append(track)
            results.append(StableBox(smooth_box(np.stack(track.boxes)), box.copy(), float(scores[i]), track.track_id,
                                     smooth_angle(track.angles)))
        self.tracks = tracks
        return results
