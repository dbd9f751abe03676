"""Tracking mode of HandPipeline: each followed hand's next box comes from its landmarks.

A hand found by the detector is followed from frame to frame: the box of frame t + 1
is the box of its frame-t landmarks, grown by BOX_MARGIN of its size on each side (the
convention the networks were trained with, training/datasets/base.py keypoint_box).
A followed hand is lost when the mean confidence of its landmarks falls below the
tracking confidence; the pipeline runs the detector only while fewer than max_hands
hands are followed, and ignores detections of hands it already follows.

The threshold travels with the weights: ``python -m training.calibrate`` picks it on
labelled data (mean landmark confidence on true boxes against boxes slid one side off the
hand) and the export writes it into the landmarks file's ``tracking_confidence`` metadata.
TRACKING_CONFIDENCE is the fallback for files without it, measured by hand for the first
shipped weights (0.39-0.57 on real_val hands, 0.12-0.27 on blank frames, p95 0.37-0.39 for
boxes off the hands).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from runtime.boxes import centre_in_any, overlaps_any

BOX_MARGIN = 0.1
"""Landmark boxes are grown by this fraction of their size on each side (as in training)."""
KEYPOINT_CONFIDENCE = 0.4
"""Landmarks below this confidence are left out of the next box (when MIN_KEYPOINTS remain)."""
MIN_KEYPOINTS = 6
"""Fewest confident landmarks that make a box; with fewer, all 21 are used."""
TRACKING_CONFIDENCE = 0.38
"""Least mean landmark confidence of a followed hand when the model file carries none (see the module docstring)."""
SAME_HAND_IOU = 0.5
"""A detection overlapping a followed hand's box by more than this (or centred in it) is that hand;
two followed hands whose next boxes overlap by more than this are one (the older stays)."""


def landmarks_to_box(landmarks: np.ndarray, frame_size: tuple[int, int] | None = None,
                     min_confidence: float = KEYPOINT_CONFIDENCE, min_points: int = MIN_KEYPOINTS,
                     margin: float = BOX_MARGIN) -> np.ndarray | None:
    """Hand box around landmarks, for cropping the hand in the next frame.

    landmarks: (21, 3) [x, y, confidence] frame pixels. Uses the landmarks whose
    confidence is at least min_confidence when there are min_points of them, else all;
    grows their box by margin of its width / height on each side. frame_size: (width,
    height) to clip the box to the frame's edges [-0.5, W - 0.5] x [-0.5, H - 0.5].
    Returns (4,) float32 x1, y1, x2, y2, or None when the clipped box is empty (the
    hand left the frame).
    """
    points = np.asarray(landmarks, dtype=np.float64).reshape(-1, 3)
    confident = points[:, 2] >= min_confidence
    xy = points[confident, :2] if confident.sum() >= min_points else points[:, :2]
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    grow = (hi - lo) * margin
    lo, hi = lo - grow, hi + grow
    if frame_size is not None:
        limit = np.array(frame_size, dtype=np.float64) - 0.5
        lo, hi = np.clip(lo, -0.5, limit), np.clip(hi, -0.5, limit)
    if (hi <= lo).any():
        return None
    return np.concatenate([lo, hi]).astype(np.float32)


def is_same_hand(box: np.ndarray, followed: np.ndarray) -> bool:
    """True when box (4,) overlaps one of the followed boxes (M, 4) by IoU > SAME_HAND_IOU or is centred in one."""
    return centre_in_any(box, followed) or overlaps_any(box, followed, SAME_HAND_IOU)


@dataclass
class FollowedHand:
    """A hand to look for in the next frame: track_id, box (4,) float32 frame pixels, detector score."""

    track_id: int
    box: np.ndarray
    score: float


class HandTracker:
    """The hands a HandPipeline follows between frames (see the module docstring).

    max_hands: most hands followed; confidence: least mean landmark confidence that
    keeps a hand followed. hands: the followed hands, oldest first.
    """

    def __init__(self, max_hands: int, confidence: float = TRACKING_CONFIDENCE) -> None:
        self.max_hands = max_hands
        self.confidence = confidence
        self.hands: list[FollowedHand] = []

    def reset(self) -> None:
        """Follow no hand."""
        self.hands = []

    @property
    def needs_detection(self) -> bool:
        """True while fewer than max_hands hands are followed."""
        return len(self.hands) < self.max_hands

    def candidates(self, boxes: np.ndarray, scores) -> tuple[np.ndarray, list[float], list[int | None]]:
        """This frame's boxes: the followed hands', then new detections that are not followed hands.

        boxes (N, 4), scores (N,): detections, best first (N = 0 on frames without
        detection). Returns (boxes (M, 4) float32, scores, track ids with None for new
        hands), at most max_hands entries.
        """
        kept = [hand.box for hand in self.hands]
        out_scores: list[float] = [hand.score for hand in self.hands]
        ids: list[int | None] = [hand.track_id for hand in self.hands]
        for box, score in zip(np.asarray(boxes, dtype=np.float32).reshape(-1, 4), scores):
            if len(kept) >= self.max_hands:
                break
            if not is_same_hand(box, np.array(kept)):
                kept.append(box)
                out_scores.append(float(score))
                ids.append(None)
        return np.array(kept, dtype=np.float32).reshape(-1, 4), out_scores, ids

    def follow(self, hands: list, followed: list[bool], frame_size: tuple[int, int]) -> list:
        """Decide which of this frame's hands to report and to follow into the next frame.

        hands: runtime.pipeline.Hand list, in candidates() order; followed: per hand,
        True when it was followed into this frame (False: detected in this frame);
        frame_size: (width, height). A followed hand whose mean landmark confidence is
        below ``confidence``, or whose next box overlaps an older hand's by more than
        SAME_HAND_IOU, is lost and not reported; a detected hand is always reported, and
        followed when it is confident and not such a duplicate.
        Returns the hands to report.
        """
        reported, self.hands = [], []
        for hand, was_followed in zip(hands, followed):
            next_box = landmarks_to_box(hand.landmarks, frame_size)
            confident = float(hand.landmarks[:, 2].mean()) >= self.confidence
            duplicate = next_box is not None and overlaps_any(next_box, [h.box for h in self.hands], SAME_HAND_IOU)
            if was_followed and (not confident or duplicate):
                continue
            reported.append(hand)
            if confident and next_box is not None and not duplicate:
                self.hands.append(FollowedHand(hand.track_id, next_box, hand.score))
        return reported
