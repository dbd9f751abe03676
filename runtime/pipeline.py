"""FastHand's hand pose pipeline: detector -> stabilizer -> crop -> landmark network -> points.

    pipeline = HandPipeline("exports", provider="cpu", max_hands=2)
    result = pipeline.process(frame)          # frame: HxWx3 uint8 BGR
    for hand in result.hands:
        hand.box, hand.score, hand.track_id, hand.landmarks   # (4,), float, int, (21, 3)
    result.to_json()                          # one JSON Lines record (docs/design.md)

Two modes. Tracking (the default, for video): a hand's crop in the next frame comes from
its landmarks (runtime/tracking.py BoxRules; turned upright along the hand with the default
tracking_crop "rotated"), and the detector runs only while fewer than max_hands hands are
followed (at the start, or after a hand's confidence fell below follow_confidence), and
while one is, on every detection_interval-th frame (DEFAULT_DETECTION_INTERVAL);
"detector" and "detector_model" are 0 on frames without detection. tracking=False runs
the detector on every frame. Either way the stabilizer smooths the boxes and keeps track
ids, and a newly detected hand's landmarks come from a second landmark pass on the crop its
first landmarks frame (refine, on by default; TwoStagePipeline.refined). Where the
detector ran and no hand is reported, the frame probe looks for a hand filling the
whole frame (frame_probe, on by default for landmarks files with hand heads;
TwoStagePipeline.probe_pass). The frame loop is runtime/two_stage.py's, shared with the
MediaPipe peers.
"""

from __future__ import annotations

import logging
from dataclasses import replace
from pathlib import Path

import numpy as np

from runtime.boxes import hand_box
from runtime.detector import HandDetector
from runtime.landmark_filter import DEFAULT_FRAME_RATE
from runtime.landmarks import LandmarkEstimator, LandmarkOutputs, region_confidence
from runtime.protocol import PipelineDescription
from runtime.results import FrameResult, Hand, Handedness
from runtime.session import SPINNING_DEFAULT, ModelSession, SessionConfig
from runtime.stabilizer import HISTORY, BoxStabilizer
from runtime.stage_timer import StageTimer
from runtime.model_info import DETECTION_THRESHOLD, FILE_NAMES, TRACKING_CONFIDENCE, int8_file_names
from runtime.tracking import BoxRules, HandTracker, Track, TurnedBox, region_bounds, region_crop
from runtime.two_stage import RegionLandmarks, TwoStagePipeline

log = logging.getLogger("fasthand")

TRACKING_CROPS = ("box", "rotated")
"""How a followed hand is cropped: its axis-aligned landmark box (the paper's), or turned so
that its wrist -> middle-finger axis is upright (MediaPipe's)."""
DEFAULT_TRACKING_CROP = "rotated"
"""Chosen on turned held-out hands (benchmarks/rotated_hands.py on the distilled val: PCK@0.2 of
the found hands 0.777 with "box", 0.882 with "rotated", over turns of 0-180 degrees; docs/stability.md)."""
DEFAULT_REFINE = True
"""Whether new detections get a second landmark pass. Chosen on the selection set (distilled
val, 519 hands, and its 90 hand-free photos; shipped 2026-12-21 pair): one pass finds 468
hands with 11 false ones, PCK@0.2 of the box 0.793 (misses count as wrong); with the second
pass 487 hands, 24 false, PCK 0.840, F1 0.938 -> 0.946 (docs/stability.md)."""

DEFAULT_FRAME_PROBE = True
"""Whether frames on which the detector ran and no hand is reported get the frame probe (two
landmark passes on the whole frame). Chosen on the selection set (distilled val, 1030 hands
and 91 hand-free photos; shipped 2026-12-24 pair, recalibrated each way): without it 991
hands found, calibrated F1 0.9735, PCK@0.2 of the box 0.899; with it 1005, 0.9829, 0.911
(probing only frames without any detection: 1001, 0.9790, 0.905; real_val: 4 -> 9 of 12
hands; docs/stability.md)."""
DEFAULT_PROBE_INTERVAL = 3
"""In tracking mode, a run of frames without hands is probed on its first frame and then on
every third: a hand that fills the frame waits at most two frames, and video without hands
pays the probe's two landmark runs on a third of its frames."""

DEFAULT_DETECTION_INTERVAL = 3
"""While some but fewer than max_hands hands are followed, the detector runs on every third
frame (runtime/tracking.py HandTracker). Chosen on the training sources' clips (7 clips,
1409 frames, shipped 2026-12-22 pair, max_hands 2), counting FastHand's hands that match
the official MediaPipe's: interval 1 matched 735 of its 1416 hands with 302 extra hands
and the detector on 1134 frames; 3 matched 753 with 267 extra and the detector on 821
frames; 5 matched 752 with 250 extra (docs/speed.md). A second hand waits at most two
frames for its detection."""


def _model_path(explicit, models_dir, filename: str) -> Path:
    return Path(explicit) if explicit is not None else Path(models_dir) / filename


def _first_given(*values: float | None) -> float:
    """The first value that is not None, as a float."""
    return float(next(v for v in values if v is not None))


class HandPipeline(TwoStagePipeline):
    """Detects hands and their 21 landmarks in BGR frames (runtime/protocol.py Pipeline).

    models_dir: folder with fasthand_detector.onnx and fasthand_landmarks.onnx (written by
    `make export`); detector_path / landmarks_path override one file each. provider:
    "cpu", "cuda" or "tensorrt"; allow_fallback: run on a slower provider (with a warning)
    instead of failing when it cannot load; fp16: TensorRT half precision. max_hands: most
    hands per frame; detection_threshold: least detector score (None: the calibrated
    score_threshold of the detector file, else DETECTION_THRESHOLD); nms_iou: NMS overlap;
    stabilize: exponential box smoothing over the last frames (track ids are kept either
    way). tracking: follow hands by their landmarks and skip the detector while max_hands
    are followed (see the module docstring); tracking_confidence: least confidence of a new
    detection to be followed, its presence when the landmarks file has hand heads (then new
    detections below it are not reported either), else its mean landmark confidence (None:
    the calibrated tracking_confidence of the landmarks file, else runtime/model_info.py
    TRACKING_CONFIDENCE); follow_confidence: least confidence that keeps a followed hand (a
    hysteresis; None: the landmarks file's calibrated follow_confidence, else
    tracking_confidence; never above tracking_confidence). detection_interval: while some
    but fewer than max_hands hands are followed, the detector runs on every
    detection_interval-th frame only (a new hand waits at most detection_interval - 1
    frames; DEFAULT_DETECTION_INTERVAL). smoothing: landmark smoothing of
    followed hands, "off", "default", "strong" (runtime/landmark_filter.py) or a
    SmoothingConfig; frame_rate: the video's frames per second, for smoothing.
    tracking_crop: "box" (a followed hand's axis-aligned landmark box) or "rotated" (that
    box along the hand's own axes, turned upright; runtime/tracking.py TurnedBox);
    detections are cropped upright either way.
    intra_op_threads: CPU threads of each network's session (0: onnxruntime's default, one
    per physical core; 1 runs each network on the calling thread); spinning: idle threads
    spin-wait between operators (runtime/session.py SPINNING_DEFAULT; docs/speed.md). int8:
    read the int8 files of models_dir (`python -m export --int8`) instead of the float ones:
    fasthand_*_int8.onnx, or with provider "tensorrt" fasthand_*_int8_trt.onnx, whose
    engine is then built with int8 enabled (fp16 as well runs the float layers in half
    precision). refine: a newly detected hand's landmarks come from a second landmark pass
    on the crop its first landmarks frame, the crop tracking would give it in the next frame
    (one more landmark run per new hand: on detection frames when tracking, on every frame
    without; DEFAULT_REFINE). frame_probe: on a frame where the detector ran and no hand
    is reported, look for one hand filling the whole frame, with the two landmark passes a
    new detection gets (reported and followed when its presence reaches
    tracking_confidence; its score is that presence); only with a landmarks file with hand
    heads, since presence decides (DEFAULT_FRAME_PROBE). probe_interval: in
    tracking mode, a run of such frames is probed on its first and then on every
    probe_interval-th frame (DEFAULT_PROBE_INTERVAL; without tracking every frame is).

    Attributes: detector (HandDetector), stabilizer (BoxStabilizer), estimator
    (LandmarkEstimator), tracker (HandTracker), tracking, detector_session /
    landmark_session (ModelSession, with .info metadata), provider (the provider that
    actually runs), weights_warnings, detection_threshold, tracking_confidence and
    follow_confidence (the values in use).
    """

    def __init__(self, models_dir="exports", *, detector_path=None, landmarks_path=None, provider="cpu",
                 max_hands=2, detection_threshold=None, nms_iou=0.45, allow_fallback=False, fp16=False,
                 stabilize=True, tracking=True, tracking_confidence=None, follow_confidence=None, smoothing="off",
                 frame_rate=DEFAULT_FRAME_RATE, tracking_crop=DEFAULT_TRACKING_CROP, intra_op_threads=0,
                 spinning=SPINNING_DEFAULT, int8=False, refine=DEFAULT_REFINE,
                 detection_interval=DEFAULT_DETECTION_INTERVAL, frame_probe=DEFAULT_FRAME_PROBE,
                 probe_interval=DEFAULT_PROBE_INTERVAL) -> None:
        super().__init__(smoothing, frame_rate)
        if max_hands < 1:
            raise ValueError(f"max_hands must be at least 1, got {max_hands}")
        if tracking_crop not in TRACKING_CROPS:
            raise ValueError(f"tracking_crop must be one of {', '.join(TRACKING_CROPS)}, got {tracking_crop!r}")
        for name, value in (("tracking_confidence", tracking_confidence), ("follow_confidence", follow_confidence)):
            if value is not None and not 0.0 <= value <= 1.0:
                raise ValueError(f"{name} is a confidence in [0, 1], got {value}")
        if probe_interval < 1:
            raise ValueError(f"probe_interval must be at least 1 (frames), got {probe_interval}")
        if intra_op_threads < 0:
            raise ValueError(f"intra_op_threads must be 0 (onnxruntime's default) or more, got {intra_op_threads}")
        trt_int8 = int8 and provider == "tensorrt"
        config = SessionConfig(provider=provider, fp16=fp16, trt_int8=trt_int8, allow_fallback=allow_fallback,
                               intra_op_threads=intra_op_threads, spinning=spinning)
        names = int8_file_names(provider) if int8 else FILE_NAMES
        self.detector_session = ModelSession(_model_path(detector_path, models_dir, names["detector"]), config,
                                             "detector")
        self.landmark_session = ModelSession(_model_path(landmarks_path, models_dir, names["landmarks"]), config,
                                             "landmarks")
        self.detection_threshold = _first_given(detection_threshold, self.detector_session.info.score_threshold,
                                                DETECTION_THRESHOLD)
        self.tracking_confidence = _first_given(tracking_confidence, self.landmark_session.info.tracking_confidence,
                                                TRACKING_CONFIDENCE)
        self.detector = HandDetector(self.detector_session, self.detection_threshold, nms_iou, max_hands)
        self.estimator = LandmarkEstimator(self.landmark_session)
        self.stabilizer = BoxStabilizer(history=HISTORY if stabilize else 0)
        info = self.landmark_session.info
        self.tracking_crop = tracking_crop
        self.tracker = HandTracker(BoxRules(info.box_margin, report_unsure_detections=not info.hand_outputs,
                                            turned=tracking_crop == "rotated"),
                                   max_hands, self.tracking_confidence,
                                   follow_confidence if follow_confidence is not None else info.follow_confidence,
                                   detection_interval)
        self.tracking = tracking
        self.refine = refine
        self.frame_probe = frame_probe and info.hand_outputs
        self.probe_interval = probe_interval
        self.max_hands = max_hands
        for warning in self.weights_warnings:
            log.warning("\n%s\n!!! %s\n%s", "!" * 78, warning, "!" * 78)

    @property
    def follow_confidence(self) -> float:
        """Least confidence that keeps a followed hand (the tracker's, at most tracking_confidence)."""
        return self.tracker.follow_confidence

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

    def describe(self) -> PipelineDescription:
        """Name, files, weights, thresholds and engines of this pipeline (runtime/protocol.py)."""
        sessions = {"detector": self.detector_session, "landmarks": self.landmark_session}
        return PipelineDescription(
            name="fasthand", label="FastHand", provider=self.provider, tracking=self.tracking,
            max_hands=self.max_hands, smoothing=self.smoother.describe(),
            detection_interval=self.tracker.detection_interval,
            files={role: s.path for role, s in sessions.items()},
            weights={role: "random" if s.info.weights_are_random else "trained" for role, s in sessions.items()},
            thresholds={"detection_threshold": self.detection_threshold,
                        "tracking_confidence": self.tracking_confidence,
                        "follow_confidence": self.follow_confidence},
            checkpoints={role: s.info.training.get("checkpoint") for role, s in sessions.items()},
            engines={role: s.engine for role, s in sessions.items()}, warnings=tuple(self.weights_warnings))

    def reset(self, frame_rate: float | None = None) -> None:
        """Forget the followed hands, their smoothing and the boxes' history (call between
        unrelated images or videos); frame_rate: the next video's frames per second."""
        super().reset(frame_rate)
        self.stabilizer.reset()

    def settle(self, tracks: list[Track]) -> list[Track]:
        """The tracks with their stabilised regions (boxes, or with the rotated tracking crop
        TurnedBoxes whose angle is smoothed too) and the stabilizer's track ids."""
        turned = [t.region if isinstance(t.region, TurnedBox) else TurnedBox(t.region, 0.0) for t in tracks]
        boxes = np.array([t.box for t in turned], dtype=np.float32).reshape(-1, 4)
        stable = self.stabilizer.update(boxes, [t.score for t in tracks], [t.track_id for t in tracks],
                                        [t.angle_deg for t in turned])
        rotated = self.tracking_crop == "rotated"
        return [replace(t, track_id=s.track_id, region=TurnedBox(s.box, s.angle) if rotated else s.box)
                for t, s in zip(tracks, stable)]

    def probe_region(self, frame: np.ndarray) -> np.ndarray | None:
        """The whole frame as a (4,) float32 box x1, y1, x2, y2 when frame_probe is on, else None."""
        if not self.frame_probe:
            return None
        height, width = frame.shape[:2]
        return np.array([0, 0, width, height], dtype=np.float32)

    def forget_regions(self) -> None:
        """Forget the boxes the stabilizer was given this frame (none of them was reported)."""
        self.stabilizer.reset()

    def crop(self, frame: np.ndarray, region) -> tuple[np.ndarray, np.ndarray]:
        box, angle_deg = region_crop(region)
        return self.estimator.preprocess(frame, box, angle_deg)

    def infer(self, tensor: np.ndarray) -> LandmarkOutputs:
        return self.estimator.infer(tensor)

    def decode(self, outputs: LandmarkOutputs, matrix: np.ndarray) -> RegionLandmarks:
        points = self.estimator.postprocess(outputs, matrix)
        right = outputs.right_probability(points) if self.landmark_session.info.reports_handedness else None
        handedness = Handedness.of_right_probability(right) if right is not None else None
        return RegionLandmarks(points, region_confidence(outputs, points), handedness, outputs.presence)

    def hand(self, track: Track, found: RegionLandmarks, frame_size: tuple[int, int]) -> Hand:
        """The hand with the bounds of the region its landmarks were found in, clipped to the frame
        (a turned crop's bounds reach past the frame's edges near them)."""
        box = hand_box(region_bounds(track.region).reshape(2, 2), 0.0, frame_size)
        return Hand(box, track.score, track.track_id, found.landmarks, found.handedness, found.presence)

    def process_with_boxes(self, frame, boxes, scores=None) -> FrameResult:
        """Like process, but with given hand boxes (N, 4) in frame pixels instead of the detector's.

        For evaluation and benchmarks (e.g. ground-truth boxes). scores: (N,), default 1.
        Every box gives a hand, from one landmark pass on that box (no refine); the followed
        hands are forgotten (the next process call detects).
        """
        timer = StageTimer(self.stage_clock)
        frame, notes = self.check_frame(frame)
        boxes = np.asarray(boxes, dtype=np.float32).reshape(-1, 4)
        scores = np.ones(len(boxes), dtype=np.float32) if scores is None else np.asarray(scores, dtype=np.float32)
        self.tracker.reset()
        with timer.stage("regions"):
            tracks = self.settle([Track(None, box, float(score)) for box, score in zip(boxes, scores)])
        hands, _ = self._landmarks(frame, tracks, timer, refine=False)
        return self._result(hands, timer, notes)
