"""Detector records gathered over a dataset, and their report (AP, recall, false positives)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from runtime.detector import Detection
from training import metrics
from training.hand_direction import DIRECTIONS, hand_direction
from training.sample import Sample

DETECTION_FLOOR = 0.01
"""Least detector score kept when measuring AP (the curve needs low-scoring boxes too)."""


@dataclass
class DetectionRecords:
    """Per-frame detections (D, 5) [x1, y1, x2, y2, score], ground-truth boxes (G, 4) and
    the direction each of those hands points (G,) (training/hand_direction.py)."""

    detections: list = field(default_factory=list)
    truths: list = field(default_factory=list)
    directions: list = field(default_factory=list)

    def add(self, found: list[Detection], sample: Sample) -> None:
        """Append one frame: the detector's detections and the sample's labelled boxes."""
        self.detections.append(detection_rows(found))
        self.truths.append(labelled_boxes(sample))
        self.directions.append([hand_direction(hand) for hand in sample.hands])


def detection_rows(found: list[Detection]) -> np.ndarray:
    """Detections as (N, 5) float64 x1, y1, x2, y2, score rows."""
    return np.array([[*d.box, d.score] for d in found], dtype=np.float64).reshape(-1, 5)


def labelled_boxes(sample: Sample) -> np.ndarray:
    """The boxes of every labelled hand of a sample, (M, 4) float64 x1, y1, x2, y2."""
    return np.array([h.box for h in sample.hands], dtype=np.float64).reshape(-1, 4)


def recall_by_direction(records: DetectionRecords, score_threshold: float) -> dict:
    """{direction: {"hands": n, "recall": share found at score_threshold, IoU 0.5}} for each
    direction some labelled hands point in."""
    found = metrics.found_truths(records.detections, records.truths, score_threshold)
    flat = np.concatenate(found) if found else np.zeros(0, dtype=bool)
    directions = np.asarray([d for frame in records.directions for d in frame])
    return {name: {"hands": int((directions == name).sum()), "recall": float(flat[directions == name].mean())}
            for name in DIRECTIONS if (directions == name).any()}


def detector_report(records: DetectionRecords, score_threshold: float) -> dict:
    """AP@0.5, recall (also per direction the hands point: recall_by_direction) and false
    positives (detections on no hand) at ``score_threshold`` over the frames; on frames
    without hands (backgrounds:) only the false positives count."""
    wrong = metrics.false_positives(records.detections, records.truths, score_threshold)
    return {
        "frames": len(records.truths),
        "gt_boxes": int(sum(len(t) for t in records.truths)),
        "ap@0.5": metrics.average_precision(records.detections, records.truths, 0.5),
        f"recall@score{score_threshold:g}": metrics.recall_at(records.detections, records.truths, score_threshold),
        f"recall_by_direction@score{score_threshold:g}": recall_by_direction(records, score_threshold),
        f"false_positives_per_frame@score{score_threshold:g}": float(wrong.mean()) if len(wrong) else None,
        f"frames_with_false_positive@score{score_threshold:g}": float((wrong > 0).mean()) if len(wrong) else None,
        "score_threshold": score_threshold,
        "ap_score_floor": DETECTION_FLOOR,
    }
