"""The frame loop every pipeline shares: detector -> regions -> per-hand crop -> landmark
model -> landmarks, with tracking (runtime/tracking.py) and one stage timer.

A pipeline subclasses TwoStagePipeline and gives:
- ``detector``: an object with ``preprocess(frame) -> (tensor, context)``,
  ``infer(tensor) -> outputs`` (a tuple) and ``postprocess(*outputs, context) -> detections``
  (best first, each with ``.score``);
- ``tracker``: a HandTracker with the pipeline's RegionRules;
- ``crop(frame, region) -> (tensor, matrix)``, ``infer(tensor) -> outputs`` and
  ``decode(outputs, matrix) -> RegionLandmarks``: the landmark stage of one region;
- ``hand(track, landmarks, frame_size) -> Hand``: the reported hand;
- optionally ``settle(tracks) -> tracks``: the regions' final boxes and ids (default: the
  tracker numbers new ones).
With ``refine`` (False here, FastHand's default: runtime/pipeline.py) a new detection's
landmarks come from a second pass on the region its first landmarks frame (``refined``).
A subclass whose ``probe_region(frame)`` gives a region gets the frame probe: on a frame
where the detector ran and no hand is reported (none followed, none of the detections sure
enough), that region (FastHand: the whole frame) takes two landmark passes as a new
detection would, so that a hand which fills the frame, where detectors fail most, is still
found (``probe_pass``); it is reported and followed when its confidence reaches the
tracker's. In tracking mode only every ``probe_interval``-th such frame of a run without
reported hands is probed, to spare the two passes on video without hands; without tracking
every frame is (its frames are unrelated).
It also implements the Pipeline protocol's ``describe()`` (runtime/protocol.py). The
reported landmarks of each followed hand pass through a LandmarkSmoother
(runtime/landmark_filter.py; ``smoothing`` "off" by default); tracking follows the
unsmoothed ones, so smoothing adds no lag to the crops.
"""

from __future__ import annotations

import logging
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from runtime.frame_format import as_bgr_frame
from runtime.landmark_filter import DEFAULT_FRAME_RATE, LandmarkSmoother, SmoothingConfig, smoothing_config
from runtime.results import FrameResult, Hand, Handedness
from runtime.stage_timer import CLOCKS, StageTimer
from runtime.tracking import HandTracker, Track

log = logging.getLogger("fasthand")


@dataclass
class RegionLandmarks:
    """What the landmark model found in one region: landmarks (21, 3) float32 [x, y,
    confidence] in frame pixels, confidence (what tracking compares with its threshold: the
    hand presence where the model has it, else FastHand's mean landmark confidence),
    handedness and presence (None where the model does not tell)."""

    landmarks: np.ndarray
    confidence: float
    handedness: Handedness | None = None
    presence: float | None = None


def timed_detection(detector, frame: np.ndarray, timer: StageTimer) -> list:
    """Run a detector (preprocess -> infer -> postprocess) on a checked BGR frame.

    Returns its detections; adds "detector" (whole stage) and "detector_model" (the network
    alone) to the timer.
    """
    with timer.stage("detector"):
        tensor, context = detector.preprocess(frame)
        with timer.stage("detector_model"):
            outputs = detector.infer(tensor)
        return detector.postprocess(*outputs, context)


class TwoStagePipeline(ABC):
    """Base of the pipelines (see the module docstring). Subclasses set detector, tracker,
    tracking (False: the detector runs on every frame), refine (a second landmark pass on
    new detections) and the landmark stage.

    smoothing: a runtime/landmark_filter.py preset name ("off", "default", "strong"), a
    SmoothingConfig or None (off); frame_rate: frames per second of the video (reset()
    changes it). stage_clock: the clock of each frame's time_ms (runtime/stage_timer.py
    CLOCKS; wall time unless a benchmark sets another).
    """

    tracker: HandTracker
    tracking: bool = True
    refine: bool = False
    probe_interval: int = 1
    stage_clock: Callable[[], float] = staticmethod(CLOCKS["wall"])

    def __init__(self, smoothing: str | SmoothingConfig | None = "off",
                 frame_rate: float = DEFAULT_FRAME_RATE) -> None:
        self.smoother = LandmarkSmoother(smoothing_config(smoothing), frame_rate)
        self.frame_index = 0
        self._unprobed = 0
        self._frame_shape: tuple[int, int] | None = None
        self._noted: set[str] = set()

    @abstractmethod
    def crop(self, frame: np.ndarray, region) -> tuple[np.ndarray, np.ndarray]:
        """The landmark model's input tensor of one region of a BGR frame, and the frame -> crop matrix."""

    @abstractmethod
    def infer(self, tensor: np.ndarray):
        """The landmark model's outputs for one input tensor."""

    @abstractmethod
    def decode(self, outputs, matrix: np.ndarray) -> RegionLandmarks:
        """The landmark model's outputs mapped back to the frame with the frame -> crop matrix."""

    @abstractmethod
    def hand(self, track: Track, found: RegionLandmarks, frame_size: tuple[int, int]) -> Hand:
        """The Hand reported for what was found in a track's region of a (width, height) frame."""

    def probe_region(self, frame: np.ndarray):
        """The region the frame probe crops in a checked BGR frame, or None for no probe (here)."""
        return None

    def forget_regions(self) -> None:
        """Forget what settle learnt from this frame's regions (here: nothing to forget)."""

    def settle(self, tracks: list[Track]) -> list[Track]:
        """This frame's tracks with their final regions and ids: new ones numbered."""
        return self.tracker.number(tracks)

    def reset(self, frame_rate: float | None = None) -> None:
        """Forget the followed hands and their smoothing (call between unrelated images or
        videos); frame_rate: the next video's frames per second (None: unchanged)."""
        self.tracker.reset()
        self.smoother.reset()
        self._unprobed = 0
        if frame_rate is not None:
            self.smoother = LandmarkSmoother(self.smoother.config, frame_rate)

    def check_frame(self, frame) -> tuple[np.ndarray, list[str]]:
        """The frame as HxWx3 uint8 BGR and the notes on its conversion (each note logged once)."""
        frame, note = as_bgr_frame(frame)
        if note is None:
            return frame, []
        if note not in self._noted:
            self._noted.add(note)
            log.warning("%s (further frames like this are converted silently)", note)
        return frame, [note]

    def detect(self, frame: np.ndarray, timer: StageTimer) -> list:
        """Detector stage on a checked BGR frame (timed into timer)."""
        return timed_detection(self.detector, frame, timer)

    def region_landmarks(self, frame: np.ndarray, region, timer: StageTimer | None = None) -> RegionLandmarks:
        """The landmark stage on one region of a checked BGR frame: crop, model, decode
        (each timed into timer when one is given)."""
        timer = timer or StageTimer(self.stage_clock)
        with timer.stage("crop"):
            tensor, matrix = self.crop(frame, region)
        with timer.stage("landmark_model"):
            outputs = self.infer(tensor)
        with timer.stage("postprocess"):
            return self.decode(outputs, matrix)

    def refined(self, frame: np.ndarray, track: Track, found: RegionLandmarks,
                timer: StageTimer | None = None) -> tuple[Track, RegionLandmarks]:
        """A new hand's second landmark pass, on the region its first landmarks frame (the crop
        tracking would give it in the next frame): (the track with that region, what the
        pass found); the track and found unchanged when the landmarks frame no region.
        Timed into timer when one is given."""
        height, width = frame.shape[:2]
        region = self.tracker.rules.from_landmarks(found.landmarks, (width, height))
        if region is None:
            return track, found
        return replace(track, region=region), self.region_landmarks(frame, region, timer)

    def probe_pass(self, frame: np.ndarray, timer: StageTimer | None = None) -> tuple[Track, RegionLandmarks] | None:
        """The frame probe of a checked BGR frame (module docstring): a landmark pass on
        probe_region, then the second pass on the region its landmarks frame; (the new track,
        whose score is the second pass's confidence as no detector scored it, what that pass
        found), or None without probe region. Timed into timer when one is given."""
        region = self.probe_region(frame)
        if region is None:
            return None
        first = self.region_landmarks(frame, region, timer)
        track, found = self.refined(frame, Track(None, region, 0.0), first, timer)
        return replace(track, score=float(found.confidence)), found

    def probe_due(self) -> bool:
        """Whether this frame, on which the detector ran and no hand was reported, gets the
        frame probe (call once per such frame): always without tracking; in tracking mode on
        the first of a run of frames without reported hands and then on every
        probe_interval-th."""
        due = not self.tracking or self._unprobed % self.probe_interval == 0
        self._unprobed += 1
        return due

    def _probed(self, frame: np.ndarray, frame_size: tuple[int, int],
                timer: StageTimer) -> tuple[list[Track], list[Hand], list[float]] | None:
        """The frame probe of a checked BGR frame of (width, height) frame_size where the
        detector ran and no hand was reported: ([its settled track], [its hand], [its
        confidence]), or None when the probe is not due or there is none. The regions
        settled before it, none of them reported, are forgotten first (forget_regions)."""
        probed = self.probe_pass(frame, timer) if self.probe_due() else None
        if probed is None:
            return None
        found = probed[1]
        with timer.stage("regions"):
            self.forget_regions()
            tracks = self.settle([probed[0]])
        return tracks, [self.hand(tracks[0], found, frame_size)], [found.confidence]

    def _landmarks(self, frame: np.ndarray, tracks: list[Track], timer: StageTimer,
                   refine: bool) -> tuple[list[Hand], list[float]]:
        hands, confidences = [], []
        frame_size = frame.shape[1], frame.shape[0]
        for track in tracks:
            found = self.region_landmarks(frame, track.region, timer)
            if refine and not track.followed:
                track, found = self.refined(frame, track, found, timer)
            hands.append(self.hand(track, found, frame_size))
            confidences.append(found.confidence)
        return hands, confidences

    def _result(self, hands: list[Hand], timer: StageTimer, notes: list[str]) -> FrameResult:
        result = FrameResult(self.frame_index, hands, timer.finish(), notes)
        self.frame_index += 1
        return result

    def process(self, frame) -> FrameResult:
        """Find the hands and landmarks in one frame (HxWx3 uint8 BGR; grayscale/BGRA converted)."""
        timer = StageTimer(self.stage_clock)
        frame, notes = self.check_frame(frame)
        if frame.shape[:2] != self._frame_shape:
            self._frame_shape = frame.shape[:2]
            self.tracker.reset()
            self.smoother.reset()
        elif not self.tracking:
            self.tracker.reset()
        due = self.tracker.detection_due()
        detections = self.detect(frame, timer) if due else []
        with timer.stage("regions"):
            tracks = self.settle(self.tracker.regions(detections))
        hands, confidences = self._landmarks(frame, tracks, timer, self.refine)
        frame_size = frame.shape[1], frame.shape[0]
        with timer.stage("postprocess"):
            hands = self.tracker.follow(tracks, hands, confidences, frame_size)
        probed = self._probed(frame, frame_size, timer) if due and not hands else None
        if probed is not None:
            with timer.stage("postprocess"):
                hands = self.tracker.follow(*probed, frame_size)
        if hands:
            self._unprobed = 0
        with timer.stage("postprocess"):
            hands = self.smoother(hands)
        return self._result(hands, timer, notes)
