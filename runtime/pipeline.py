"""The whole hand pose pipeline: detector -> stabilizer -> crop -> landmark network -> points.

    pipeline = HandPipeline("exports", provider="cpu", max_hands=2)
    result = pipeline.process(frame)          # frame: HxWx3 uint8 BGR
    for hand in result.hands:
        hand.box, hand.score, hand.track_id, hand.landmarks   # (4,), float, int, (21, 3)
    result.to_json()                          # one JSON Lines record (docs/design.md)

Two modes. Tracking (the default, for video): a hand's box in the next frame comes from
its landmarks (runtime/tracking.py), and the detector runs only while fewer than
max_hands hands are followed (at the start, or after a hand's mean landmark confidence
fell below tracking_confidence); "detector" and "detector_model" are 0 on frames
without detection. tracking=False runs the detector on every frame. Either way the
stabilizer smooths the boxes and keeps track ids.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from runtime.detector import Detection, HandDetector
from runtime.frames import as_bgr_frame
from runtime.landmarks import LandmarkEstimator
from runtime.session import ModelSession, SessionConfig
from runtime.stabilizer import HISTORY, BoxStabilizer
from runtime.tracking import TRACKING_CONFIDENCE, HandTracker

log = logging.getLogger("fasthand")

DETECTION_THRESHOLD = 0.5
"""Least detector score when neither the caller nor the detector file (score_threshold) gives one."""
DETECTOR_FILE = "fasthand_detector.onnx"
LANDMARKS_FILE = "fasthand_landmarks.onnx"
STAGES = ("detector", "detector_model", "stabilizer", "crop", "landmark_model", "postprocess", "total")
"""Keys of FrameResult.time_ms (milliseconds). detector includes letterbox, model and NMS;
detector_model is its network part alone (both 0 on tracked frames without detection);
stabilizer includes, in tracking mode, choosing the new detections; crop includes the
input normalisation; crop, landmark_model and postprocess (in tracking mode with the next
boxes) add up over the frame's hands; total is the whole call."""


@dataclass(frozen=True)
class Handedness:
    """Which hand it is: label "Left" or "Right" (the person's own hand, in an image that is
    not mirrored: docs/handedness.md) and score, the probability of that label in [0.5, 1]."""

    label: str
    score: float

    def to_json(self) -> dict:
        return {"label": self.label, "score": round(float(self.score), 4)}


@dataclass
class Hand:
    """One hand in a frame.

    box: (4,) float32 x1, y1, x2, y2 (stabilised: the box its landmarks were found in) in
    frame pixels; score: detector score (in tracking mode, of the detection that started
    the track); track_id: stable id while the hand is followed; landmarks: (21, 3)
    float32 [x, y, confidence] in frame pixels; handedness: a Handedness, or None where the
    pipeline's models do not tell.
    """

    box: np.ndarray
    score: float
    track_id: int
    landmarks: np.ndarray
    handedness: Handedness | None = None

    def to_json(self) -> dict:
        """The hand as a JSON-ready dict (docs/design.md format; "handedness" only where known)."""
        record = {
            "box": [round(float(v), 2) for v in self.box],
            "score": round(float(self.score), 4),
            "track_id": int(self.track_id),
            "landmarks": [[round(float(x), 2), round(float(y), 2), round(float(c), 4)] for x, y, c in self.landmarks],
        }
        if self.handedness is not None:
            record["handedness"] = self.handedness.to_json()
        return record


@dataclass
class FrameResult:
    """Everything found in one frame: frame_index, hands, time_ms per stage, notes on conversions."""

    frame_index: int
    hands: list[Hand] = field(default_factory=list)
    time_ms: dict[str, float] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def to_json(self) -> dict:
        """One JSON Lines record: {"frame", "time_ms", "hands"} (docs/design.md format)."""
        return {
            "frame": int(self.frame_index),
            "time_ms": {k: round(float(v), 3) for k, v in self.time_ms.items()},
            "hands": [hand.to_json() for hand in self.hands],
        }


def _model_path(explicit, models_dir, filename: str) -> Path:
    return Path(explicit) if explicit is not None else Path(models_dir) / filename


def _first_given(*values: float | None) -> float:
    """The first value that is not None, as a float."""
    return float(next(v for v in values if v is not None))


def timed_detection(detector, frame: np.ndarray, time_ms: dict) -> list:
    """Run a detector wrapper (preprocess -> infer -> postprocess) on a checked BGR frame.

    Returns what its postprocess returns; adds "detector" (whole stage) and
    "detector_model" (the network alone), in milliseconds, to time_ms.
    """
    start = time.perf_counter()
    tensor, letterbox = detector.preprocess(frame)
    model_start = time.perf_counter()
    outputs = detector.infer(tensor)
    model_end = time.perf_counter()
    found = detector.postprocess(*outputs, letterbox)
    time_ms["detector"] = (time.perf_counter() - start) * 1e3
    time_ms["detector_model"] = (model_end - model_start) * 1e3
    return found


class HandPipeline:
    """Detects hands and their 21 landmarks in BGR frames.

    models_dir: folder with fasthand_detector.onnx and fasthand_landmarks.onnx (written by
    `make export`); detector_path / landmarks_path override one file each. provider:
    "cpu", "cuda" or "tensorrt"; allow_fallback: run on a slower provider (with a warning)
    instead of failing when it cannot load; fp16: TensorRT half precision. max_hands: most
    hands per frame; detection_threshold: least detector score (None: the calibrated
    score_threshold of the detector file, else DETECTION_THRESHOLD); nms_iou: NMS overlap;
    stabilize: exponential box smoothing over the last frames (track ids are kept either
    way). tracking: follow hands by their landmarks and skip the detector while max_hands
    are followed (see the module docstring); tracking_confidence: least mean landmark
    confidence of a followed hand (None: the calibrated tracking_confidence of the
    landmarks file, else runtime/tracking.py TRACKING_CONFIDENCE).

    Attributes: detector (HandDetector), stabilizer (BoxStabilizer), estimator
    (LandmarkEstimator), tracker (HandTracker, or None without tracking),
    detector_session / landmark_session (ModelSession, with .info metadata), provider
    (the provider that actually runs), weights_warnings, detection_threshold and
    tracking_confidence (the values in use).
    """

    def __init__(self, models_dir="exports", *, detector_path=None, landmarks_path=None, provider="cpu",
                 max_hands=2, detection_threshold=None, nms_iou=0.45, allow_fallback=False, fp16=False,
                 stabilize=True, tracking=True, tracking_confidence=None) -> None:
        if max_hands < 1:
            raise ValueError(f"max_hands must be at least 1, got {max_hands}")
        if tracking_confidence is not None and not 0.0 <= tracking_confidence <= 1.0:
            raise ValueError(f"tracking_confidence is a landmark confidence in [0, 1], got {tracking_confidence}")
        config = SessionConfig(provider=provider, fp16=fp16, allow_fallback=allow_fallback)
        self.detector_session = ModelSession(_model_path(detector_path, models_dir, DETECTOR_FILE), config, "detector")
        self.landmark_session = ModelSession(_model_path(landmarks_path, models_dir, LANDMARKS_FILE), config, "landmarks")
        self.detection_threshold = _first_given(detection_threshold, self.detector_session.info.score_threshold,
                                                DETECTION_THRESHOLD)
        self.tracking_confidence = _first_given(tracking_confidence, self.landmark_session.info.tracking_confidence,
                                                TRACKING_CONFIDENCE)
        self.detector = HandDetector(self.detector_session, self.detection_threshold, nms_iou, max_hands)
        self.estimator = LandmarkEstimator(self.landmark_session)
        self.stabilizer = BoxStabilizer(history=HISTORY if stabilize else 0)
        self.tracker = HandTracker(max_hands, self.tracking_confidence) if tracking else None
        self._frame_shape: tuple[int, int] | None = None
        self.frame_index = 0
        self._noted: set[str] = set()
        for warning in self.weights_warnings:
            log.warning("\n%s\n!!! %s\n%s", "!" * 78, warning, "!" * 78)

    def reset(self) -> None:
        """Forget the tracked hands (call between unrelated images or videos)."""
        self.stabilizer.reset()
        if self.tracker is not None:
            self.tracker.reset()

    @property
    def tracking(self) -> bool:
        """True in tracking mode (the detector runs only while fewer than max_hands hands are followed)."""
        return self.tracker is not None

    @property
    def provider(self) -> str:
        """Provider that actually runs: "cpu", "cuda", "tensorrt", or "detector/landmarks" when they differ."""
        det, lm = self.detector_session.provider, self.landmark_session.provider
        return det if det == lm else f"{det}/{lm}"

    @property
    def weights_warnings(self) -> list[str]:
        """The weights_warning of each model with untrained weights (empty when both are trained)."""
        warnings = []
        for session in (self.detector_session, self.landmark_session):
            if session.info.weights_are_random:
                text = session.info.weights_warning or "weights are random (untrained)"
                warnings.append(f"{session.info.kind} model: {text}")
        return warnings

    def _frame(self, frame) -> tuple[np.ndarray, list[str]]:
        frame, note = as_bgr_frame(frame)
        if note is None:
            return frame, []
        if note not in self._noted:
            self._noted.add(note)
            log.warning("%s (further frames like this are converted silently)", note)
        return frame, [note]

    def detect(self, frame: np.ndarray, time_ms: dict) -> list[Detection]:
        """Detector stage on a checked BGR frame; adds "detector" and "detector_model" (ms) to time_ms."""
        return timed_detection(self.detector, frame, time_ms)

    def _hands(self, frame: np.ndarray, boxes: np.ndarray, scores, time_ms: dict, track_ids=None) -> list[Hand]:
        start = time.perf_counter()
        tracked = self.stabilizer.update(boxes, scores, track_ids)
        time_ms["stabilizer"] += (time.perf_counter() - start) * 1e3
        time_ms.update(crop=0.0, landmark_model=0.0, postprocess=0.0)
        hands = []
        for item in tracked:
            t0 = time.perf_counter()
            tensor, matrix = self.estimator.preprocess(frame, item.box)
            t1 = time.perf_counter()
            heatmaps = self.estimator.infer(tensor)
            t2 = time.perf_counter()
            points = self.estimator.postprocess(heatmaps, matrix)
            t3 = time.perf_counter()
            time_ms["crop"] += (t1 - t0) * 1e3
            time_ms["landmark_model"] += (t2 - t1) * 1e3
            time_ms["postprocess"] += (t3 - t2) * 1e3
            hands.append(Hand(item.box, item.score, item.track_id, points))
        return hands

    def _result(self, hands: list[Hand], time_ms: dict, notes: list[str], start: float) -> FrameResult:
        time_ms["total"] = (time.perf_counter() - start) * 1e3
        result = FrameResult(self.frame_index, hands, time_ms, notes)
        self.frame_index += 1
        return result

    def process(self, frame) -> FrameResult:
        """Find the hands and landmarks in one frame (HxWx3 uint8 BGR; grayscale/BGRA converted)."""
        start = time.perf_counter()
        frame, notes = self._frame(frame)
        time_ms: dict[str, float] = {"detector": 0.0, "detector_model": 0.0, "stabilizer": 0.0}
        if self.tracker is None:
            detections = self.detect(frame, time_ms)
            boxes = np.array([d.box for d in detections], dtype=np.float32).reshape(-1, 4)
            hands = self._hands(frame, boxes, [d.score for d in detections], time_ms)
        else:
            hands = self._track(frame, time_ms)
        return self._result(hands, time_ms, notes, start)

    def _track(self, frame: np.ndarray, time_ms: dict) -> list[Hand]:
        """Tracking mode: followed hands' boxes plus, while fewer than max_hands are followed, new detections."""
        if frame.shape[:2] != self._frame_shape:
            self._frame_shape = frame.shape[:2]
            self.tracker.reset()
        detections = self.detect(frame, time_ms) if self.tracker.needs_detection else []
        start = time.perf_counter()
        boxes, scores, track_ids = self.tracker.candidates(
            np.array([d.box for d in detections], dtype=np.float32).reshape(-1, 4), [d.score for d in detections])
        time_ms["stabilizer"] = (time.perf_counter() - start) * 1e3
        hands = self._hands(frame, boxes, scores, time_ms, track_ids)
        start = time.perf_counter()
        height, width = frame.shape[:2]
        hands = self.tracker.follow(hands, [tid is not None for tid in track_ids], (width, height))
        time_ms["postprocess"] += (time.perf_counter() - start) * 1e3
        return hands

    def process_with_boxes(self, frame, boxes, scores=None) -> FrameResult:
        """Like process, but with given hand boxes (N, 4) in frame pixels instead of the detector's.

        For evaluation and benchmarks (e.g. ground-truth boxes). scores: (N,), default 1.
        time_ms has no detector keys. In tracking mode the followed hands are forgotten
        (the next process call detects).
        """
        start = time.perf_counter()
        frame, notes = self._frame(frame)
        boxes = np.asarray(boxes, dtype=np.float32).reshape(-1, 4)
        scores = np.ones(len(boxes), dtype=np.float32) if scores is None else np.asarray(scores, dtype=np.float32)
        if self.tracker is not None:
            self.tracker.reset()
        time_ms: dict[str, float] = {"stabilizer": 0.0}
        hands = self._hands(frame, boxes, scores, time_ms)
        return self._result(hands, time_ms, notes, start)
