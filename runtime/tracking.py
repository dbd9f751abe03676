"""Tracking mode of every pipeline: each followed hand's next crop region comes from its landmarks.

One HandTracker serves FastHand (runtime/pipeline.py) and the MediaPipe peers
(runtime/peer/pipeline.py); what differs between them is a RegionRules object:

- ``from_detection(detection)``: a detection's crop region (FastHand: its box; the peers:
  the rotated region of a palm);
- ``from_landmarks(landmarks, frame_size)``: the next frame's region of a hand, or None when
  the hand left the frame;
- ``merge(detected, followed, max_hands)``: this frame's regions from the new detections
  and the followed hands;
- ``is_duplicate(region, kept)``: whether a next region repeats one already followed;
- ``report_unsure_detections``: whether a newly detected hand below the tracking
  confidence is still reported (FastHand) or dropped (the peers).

The detector runs only while fewer than max_hands hands are followed, and while at least one
is followed only on every detection_interval-th frame (1: on each such frame, as MediaPipe
does; a new hand then waits at most detection_interval - 1 frames). A followed hand is
lost when its confidence (the hand presence of the peers and of FastHand files with hand
heads; else FastHand's mean landmark confidence) falls below the follow confidence, or
when its next region repeats an older hand's. The follow confidence is the tracking
confidence unless a lower one is given: a hysteresis, so that a hand once found is not
dropped on the first frame its crop looks a little less like a hand (FastHand's is chosen
on video: training/calibrate_follow.py).

FastHand's threshold travels with the weights: ``python -m training.calibrate`` picks it
on labelled data (mean landmark confidence on true boxes against boxes slid one side off
the hand) and the export writes it into the landmarks file's ``tracking_confidence``
metadata. runtime/model_info.py TRACKING_CONFIDENCE is the fallback for files without it,
measured by hand for the first shipped weights (0.39-0.57 on real_val hands, 0.12-0.27 on blank frames, p95
0.37-0.39 for boxes off the hands).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Protocol

import numpy as np

from runtime.boxes import box_area, centre_in_any, hand_box, overlaps_any
from runtime.crop_framing import landmarks_rotation, turned_bounding_box

KEYPOINT_CONFIDENCE = 0.4
"""Landmarks below this confidence are left out of FastHand's next box (when MIN_KEYPOINTS remain)."""
MIN_KEYPOINTS = 6
"""Fewest confident landmarks that make a box; with fewer, all 21 are used."""
SAME_HAND_IOU = 0.5
"""A detection overlapping a followed hand's box by more than this (or centred in it) is that hand;
two followed hands whose next boxes overlap by more than this are one (the older stays)."""


@dataclass(frozen=True)
class Track:
    """A hand region to crop in this frame.

    track_id: the hand's id (None for a new detection until the pipeline numbers it);
    region: what the pipeline crops (FastHand: a (4,) float32 box; the peers: a HandRegion);
    score: the detector score of the detection that started it; followed: True when it was
    followed into this frame from the previous one.
    """

    track_id: int | None
    region: Any
    score: float
    followed: bool = False


class RegionRules(Protocol):
    """How one pipeline turns detections and landmarks into crop regions (module docstring)."""

    report_unsure_detections: bool

    def from_detection(self, detection) -> Any: ...

    def from_landmarks(self, landmarks: np.ndarray, frame_size: tuple[int, int]) -> Any | None: ...

    def merge(self, detected: list[Track], followed: list[Track], max_hands: int) -> list[Track]: ...

    def is_duplicate(self, region, kept: list) -> bool: ...


def confident_landmark_box(landmarks: np.ndarray, margin: float, frame_size: tuple[int, int] | None = None,
                           min_confidence: float = KEYPOINT_CONFIDENCE,
                           min_points: int = MIN_KEYPOINTS) -> np.ndarray | None:
    """FastHand's next box of a hand: hand_box of its landmarks whose confidence is at least
    min_confidence when there are min_points of them, else of all.

    landmarks: (21, 3) [x, y, confidence] frame pixels; margin: the landmarks file's
    box_margin; frame_size: (width, height) to clip to. Returns (4,) float32 x1, y1, x2,
    y2, or None when the clipped box is empty (the hand left the frame).
    """
    box = hand_box(box_points(landmarks, min_confidence, min_points), margin, frame_size)
    return box if box_area(box)[0] > 0 else None


def box_points(landmarks: np.ndarray, min_confidence: float = KEYPOINT_CONFIDENCE,
               min_points: int = MIN_KEYPOINTS) -> np.ndarray:
    """The landmarks (21, 3) [x, y, confidence] a next box is made of: (K, 3) float64, those
    whose confidence is at least min_confidence when there are min_points of them, else all."""
    points = np.asarray(landmarks, dtype=np.float64).reshape(-1, 3)
    confident = points[:, 2] >= min_confidence
    return points[confident] if confident.sum() >= min_points else points


def is_same_hand(box: np.ndarray, followed: np.ndarray) -> bool:
    """True when box (4,) overlaps one of the followed boxes (M, 4) by IoU > SAME_HAND_IOU or is centred in one."""
    return centre_in_any(box, followed) or overlaps_any(box, followed, SAME_HAND_IOU)


@dataclass(frozen=True)
class TurnedBox:
    """A hand's crop turned upright: box (4,) float32 x1, y1, x2, y2 of the hand along its own
    axes, centred where the hand is in frame pixels, and angle_deg, the CropRegion angle
    (runtime/crop_framing.py) that turns the wrist -> middle-finger axis upright. crop_hand(
    frame, box, ..., angle_deg) crops it."""

    box: np.ndarray
    angle_deg: float

    def bounds(self) -> np.ndarray:
        """(4,) float32 axis-aligned box of the turned rectangle in frame pixels."""
        centre, half = (self.box[:2] + self.box[2:]) / 2.0, (self.box[2:] - self.box[:2]) / 2.0
        theta = np.deg2rad(self.angle_deg)
        c, s = abs(np.cos(theta)), abs(np.sin(theta))
        extent = np.array([c * half[0] + s * half[1], s * half[0] + c * half[1]])
        return np.concatenate([centre - extent, centre + extent]).astype(np.float32)


def region_bounds(region) -> np.ndarray:
    """(4,) float32 axis-aligned frame box of a FastHand region (a box, or a TurnedBox's bounds)."""
    return region.bounds() if isinstance(region, TurnedBox) else np.asarray(region, dtype=np.float32)


def region_crop(region) -> tuple[np.ndarray, float]:
    """A FastHand region (a box, or a TurnedBox) -> (box (4,) float32, angle_deg), what
    runtime/landmarks.py crop_hand takes to crop it."""
    if isinstance(region, TurnedBox):
        return region.box, float(region.angle_deg)
    return np.asarray(region, dtype=np.float32), 0.0


def turned_landmark_box(landmarks: np.ndarray, margin: float, frame_size: tuple[int, int]) -> TurnedBox | None:
    """FastHand's next turned region of a hand: its rotation from the landmarks
    (crop_framing.landmarks_rotation), and the box of its confident landmarks (as
    confident_landmark_box picks them) along the turned axes, grown by margin. Returns None
    when the box's bounds clipped to the frame (width, height) are empty (the hand left it)."""
    rotation = landmarks_rotation(np.asarray(landmarks, dtype=np.float64).reshape(-1, 3))
    centre, size = turned_bounding_box(box_points(landmarks), rotation)
    half = size * (0.5 + margin)
    turned = TurnedBox(np.concatenate([centre - half, centre + half]).astype(np.float32), -float(np.rad2deg(rotation)))
    in_frame = hand_box(turned.bounds().reshape(2, 2), 0.0, frame_size)
    return turned if box_area(in_frame)[0] > 0 else None


@dataclass(frozen=True)
class BoxRules:
    """FastHand's RegionRules: regions are axis-aligned boxes (4,) float32 in frame pixels, or
    with turned, a followed hand's region is a TurnedBox (its crop turned upright, as
    MediaPipe turns its crops; detections stay boxes).

    margin: growth of the landmark box on each side (the landmarks file's box_margin).
    The followed hands come first, then the new detections, best first, at most max_hands
    in all; a detection that is the same hand (is_same_hand) as one already taken is dropped.
    """

    margin: float
    report_unsure_detections: bool = True
    turned: bool = False

    def from_detection(self, detection) -> np.ndarray:
        return detection.box

    def from_landmarks(self, landmarks: np.ndarray, frame_size: tuple[int, int]) -> np.ndarray | TurnedBox | None:
        if self.turned:
            return turned_landmark_box(landmarks, self.margin, frame_size)
        return confident_landmark_box(landmarks, self.margin, frame_size)

    def merge(self, detected: list[Track], followed: list[Track], max_hands: int) -> list[Track]:
        kept = list(followed)
        for track in detected:
            if len(kept) >= max_hands:
                break
            taken = np.array([region_bounds(t.region) for t in kept], dtype=np.float32).reshape(-1, 4)
            if not is_same_hand(region_bounds(track.region), taken):
                kept.append(track)
        return kept[:max_hands]

    def is_duplicate(self, region, kept: list) -> bool:
        taken = np.array([region_bounds(r) for r in kept], dtype=np.float32).reshape(-1, 4)
        return overlaps_any(region_bounds(region), taken, SAME_HAND_IOU)


class HandTracker:
    """The hands a pipeline follows between frames (see the module docstring).

    rules: the pipeline's RegionRules; max_hands: most hands followed; confidence: least
    confidence of a new detection for it to be followed (and, with rules that do not report
    unsure detections, reported); follow_confidence: least confidence that keeps a followed
    hand followed (None: confidence; never above it); detection_interval: while some but
    fewer than max_hands hands are followed, the detector runs on every detection_interval-th
    frame only (1: every frame; with no hand followed it always runs). followed: the hands to
    look for in the next frame, oldest first.
    """

    def __init__(self, rules: RegionRules, max_hands: int, confidence: float,
                 follow_confidence: float | None = None, detection_interval: int = 1) -> None:
        if detection_interval < 1:
            raise ValueError(f"detection_interval must be at least 1 (frames), got {detection_interval}")
        self.rules = rules
        self.max_hands = max_hands
        self.confidence = confidence
        self._follow_confidence = follow_confidence
        self.detection_interval = detection_interval
        self.followed: list[Track] = []
        self._next_id = 1
        self._frames_since_detection = 0

    @property
    def follow_confidence(self) -> float:
        """Least confidence that keeps a followed hand: the one given, at most confidence."""
        return self.confidence if self._follow_confidence is None else min(self._follow_confidence, self.confidence)

    @follow_confidence.setter
    def follow_confidence(self, value: float | None) -> None:
        self._follow_confidence = value

    def reset(self) -> None:
        """Follow no hand (ids keep increasing)."""
        self.followed = []
        self._frames_since_detection = 0

    def detection_due(self) -> bool:
        """Whether the detector runs on this frame (call once per frame, before regions): with
        no hand followed, yes; with max_hands followed, no; in between, when the last
        detection was detection_interval or more frames ago (so on every frame at interval 1)."""
        if len(self.followed) >= self.max_hands:
            due = False
        elif not self.followed:
            due = True
        else:
            due = self._frames_since_detection + 1 >= self.detection_interval
        self._frames_since_detection = 0 if due else self._frames_since_detection + 1
        return due

    def regions(self, detections: list) -> list[Track]:
        """This frame's regions: the rules' merge of the detections (best first; none on frames
        without detection) with the followed hands. New ones have track_id None."""
        detected = [Track(None, self.rules.from_detection(d), float(d.score)) for d in detections]
        return self.rules.merge(detected, self.followed, self.max_hands)

    def number(self, tracks: list[Track]) -> list[Track]:
        """The tracks, each new one (track_id None) given the next free id."""
        numbered = []
        for track in tracks:
            if track.track_id is None:
                track = replace(track, track_id=self._next_id)
                self._next_id += 1
            numbered.append(track)
        return numbered

    def follow(self, tracks: list[Track], hands: list, confidences: list[float],
               frame_size: tuple[int, int]) -> list:
        """Decide which of this frame's hands to report and to follow into the next frame.

        tracks: this frame's numbered regions; hands: the runtime.results.Hand found in
        each; confidences: each hand's confidence; frame_size: (width, height). A followed
        hand below ``follow_confidence``, or whose next region repeats an older hand's, is
        lost and not reported; a new detection is reported when the rules report unsure
        detections or it reaches ``confidence``, and followed when it does and is no duplicate.
        Returns the hands to report.
        """
        reported, self.followed = [], []
        for track, hand, confidence in zip(tracks, hands, confidences):
            next_region = self.rules.from_landmarks(hand.landmarks, frame_size)
            confident = confidence >= (self.follow_confidence if track.followed else self.confidence)
            duplicate = next_region is not None and self.rules.is_duplicate(
                next_region, [t.region for t in self.followed])
            must_be_sure = track.followed or not self.rules.report_unsure_detections
            if must_be_sure and (not confident or duplicate):
                continue
            reported.append(hand)
            if confident and next_region is not None and not duplicate:
                self.followed.append(Track(hand.track_id, next_region, track.score, followed=True))
        return reported
