"""What every pipeline returns: Hand, Handedness and FrameResult, and the stage names of
FrameResult.time_ms. FastHand's pipeline (runtime/pipeline.py) and the MediaPipe peers
(runtime/peer/pipeline.py) return exactly these types, so one JSON Lines format and one
overlay serve them all (docs/design.md, "JSON Lines")."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

STAGES = ("detector", "detector_model", "regions", "crop", "landmark_model", "postprocess", "total")
"""Keys of FrameResult.time_ms (milliseconds), the same in every pipeline:
detector: letterbox, network and decoding of the hand (or palm) detector; detector_model:
its network alone (both 0 on tracked frames without detection); regions: choosing this
frame's crop regions (followed hands and new detections associated, FastHand's boxes
smoothed, track ids given); crop, landmark_model, postprocess: per hand, summed over the
frame's hands (crop includes the input normalisation; postprocess the mapping back to the
frame and, in tracking mode, the next frame's regions); total: the whole call."""


def json_number(value, digits: int) -> float | None:
    """value rounded to digits decimals, or None (JSON null) when it is NaN or infinite:
    JSON has no NaN, and a reader must not choke on one bad frame."""
    number = float(value)
    return round(number, digits) if math.isfinite(number) else None


@dataclass(frozen=True)
class Handedness:
    """Which hand it is: label "Left" or "Right" (the person's own hand, in an image that is
    not mirrored: docs/handedness.md) and score, the probability of that label in [0.5, 1]."""

    label: str
    score: float

    @classmethod
    def of_right_probability(cls, right: float) -> Handedness:
        """The Handedness of a probability that the hand is the person's right hand."""
        return cls("Right", right) if right >= 0.5 else cls("Left", 1.0 - right)

    def to_json(self) -> dict:
        return {"label": self.label, "score": json_number(self.score, 4)}


@dataclass(frozen=True)
class Gesture:
    """The gesture a hand shows (runtime/gestures.py): label, a class name of the chosen
    set, and score, the classifier's probability of it in this frame, in [0, 1]."""

    label: str
    score: float

    def to_json(self) -> dict:
        return {"label": self.label, "score": json_number(self.score, 4)}


@dataclass
class Hand:
    """One hand in a frame.

    box: (4,) float32 x1, y1, x2, y2 in frame pixels (FastHand: the stabilised box its
    landmarks were found in, clipped to the frame; peers: the box of the landmarks); score:
    FastHand's detector score (in tracking mode, of the detection that started the track),
    a peer's hand presence; track_id: stable id while the hand is followed;
    landmarks: (21, 3) float32 [x, y, confidence] in frame pixels; handedness: a Handedness,
    or None where the pipeline's models do not tell; presence: P(this is a hand) from the landmark model (the
    peers' hand presence, FastHand's presence output), None where the model has none;
    gesture: a Gesture where gestures are recognised, else None.
    """

    box: np.ndarray
    score: float
    track_id: int
    landmarks: np.ndarray
    handedness: Handedness | None = None
    presence: float | None = None
    gesture: Gesture | None = None

    def to_json(self) -> dict:
        """The hand as a JSON-ready dict (docs/design.md format; "handedness", "presence" and
        "gesture" only where known)."""
        record = {
            "box": [json_number(v, 2) for v in self.box],
            "score": json_number(self.score, 4),
            "track_id": int(self.track_id),
            "landmarks": [[json_number(x, 2), json_number(y, 2), json_number(c, 4)] for x, y, c in self.landmarks],
        }
        if self.handedness is not None:
            record["handedness"] = self.handedness.to_json()
        if self.presence is not None:
            record["presence"] = json_number(self.presence, 4)
        if self.gesture is not None:
            record["gesture"] = self.gesture.to_json()
        return record


@dataclass
class FrameResult:
    """Everything found in one frame: frame_index, hands, time_ms per stage (STAGES), notes on conversions."""

    frame_index: int
    hands: list[Hand] = field(default_factory=list)
    time_ms: dict[str, float] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def to_json(self) -> dict:
        """One JSON Lines record: {"frame", "time_ms", "hands"} (docs/design.md format)."""
        return {
            "frame": int(self.frame_index),
            "time_ms": {k: json_number(v, 3) for k, v in self.time_ms.items()},
            "hands": [hand.to_json() for hand in self.hands],
        }
