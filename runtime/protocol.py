"""The interface every hand pipeline implements, so that no caller needs to know which one it holds.

    pipeline.process(frame) -> FrameResult    # runtime/results.py
    pipeline.reset(frame_rate=None)           # between unrelated images or videos (and a video's FPS)
    pipeline.describe() -> PipelineDescription

FastHand (runtime/pipeline.py HandPipeline) and the MediaPipe peers (runtime/peer/pipeline.py
PeerPipeline) implement it; runtime/pipeline_choice.py make_pipeline opens either by name.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from runtime.results import FrameResult


def thresholds_text(thresholds: dict[str, float]) -> str:
    """{"detection_threshold": 0.28, ...} -> "detection threshold 0.28, ..." (values %g)."""
    return ", ".join(f"{name.replace('_', ' ')} {value:g}" for name, value in thresholds.items())


def ordinal(number: int) -> str:
    """2 -> "2nd", 3 -> "3rd", 11 -> "11th", 21 -> "21st"."""
    suffix = "th" if 10 <= number % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(number % 10, "th")
    return f"{number}{suffix}"


@dataclass(frozen=True)
class PipelineDescription:
    """What a pipeline is and runs.

    name: its --model name ("fasthand", "mediapipe", ...); label: the name to print;
    provider: the provider that actually runs ("cpu", "cuda", "tensorrt", or "a/b" when the
    two models differ); tracking: True in tracking mode; max_hands: most hands per frame;
    detection_interval: in tracking mode, while some but fewer than max_hands hands are
    followed, the detector runs on every detection_interval-th frame (1: every frame);
    smoothing: the landmark smoothing in use ("off", or its One-Euro settings as text);
    files: {"detector", "landmarks"} model file paths; weights: {"detector", "landmarks"}
    "trained", "random" or "pretrained (MODEL SET)"; thresholds: the operating point in use,
    {name: value} (FastHand: detection_threshold and tracking_confidence, the calibrated
    values of its files unless given; the peers: detection_threshold and
    presence_threshold); checkpoints: {"detector", "landmarks"} the weights file each
    model was exported from (None where unknown, e.g. the peers); engines: {"detector", "landmarks"} {"runtime", "providers",
    "threads"} of each model's session; warnings: one line per untrained model.
    """

    name: str
    label: str
    provider: str
    tracking: bool
    max_hands: int
    smoothing: str
    files: dict[str, str]
    weights: dict[str, str]
    thresholds: dict[str, float]
    checkpoints: dict[str, str | None] = field(default_factory=dict)
    engines: dict[str, dict] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()
    detection_interval: int = 1

    def mode_text(self) -> str:
        """"tracking", "tracking, detector every 3rd frame while a hand is followed" or "detector
        on every frame"."""
        if not self.tracking:
            return "detector on every frame"
        if self.detection_interval == 1:
            return "tracking"
        return f"tracking, detector every {ordinal(self.detection_interval)} frame while a hand is followed"

    def thresholds_text(self) -> str:
        """The thresholds as text (thresholds_text)."""
        return thresholds_text(self.thresholds)

    def to_json(self) -> dict:
        """The description as a JSON-ready dict."""
        record = asdict(self)
        record["warnings"] = list(self.warnings)
        return record


@runtime_checkable
class Pipeline(Protocol):
    """A hand pipeline: BGR frames in, FrameResults out (see the module docstring)."""

    def process(self, frame: np.ndarray) -> FrameResult: ...

    def reset(self, frame_rate: float | None = None) -> None: ...

    def describe(self) -> PipelineDescription: ...
