"""Keypoint records gathered over a dataset, and their report (training/metrics.py)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from runtime.keypoints import KEYPOINT_NAMES
from training import metrics
from training.hand_direction import DIRECTIONS, hand_direction
from training.hand_view import VIEWS, hand_view
from training.sample import HandAnnotation, Sample


NON_FINITE = 1e6
"""Coordinate given to every keypoint of a prediction that held NaN or Infinity: counts as wrong."""


def scored_hands(sample: Sample) -> list[HandAnnotation]:
    """The labelled hands of a sample with at least one visible keypoint (those the metrics score)."""
    return [hand for hand in sample.hands if hand.visible.any()]


@dataclass
class KeypointRecords:
    """Per-hand arrays gathered over a dataset: pred/gt (H, 21, 2), visible (H, 21), boxes (H, 4), sizes (H, 2),
    views (H,) the side of each hand in view (training/hand_view.py), directions (H,) the way
    each hand points (training/hand_direction.py); for a full pipeline also
    false_hands, per frame the hands it reported that match no labelled hand."""

    pred: list = field(default_factory=list)
    gt: list = field(default_factory=list)
    visible: list = field(default_factory=list)
    boxes: list = field(default_factory=list)
    sizes: list = field(default_factory=list)
    views: list = field(default_factory=list)
    directions: list = field(default_factory=list)
    non_finite: int = 0
    false_hands: list = field(default_factory=list)

    def add(self, pred: np.ndarray, hand: HandAnnotation, image_size: tuple[int, int]) -> None:
        """Append one hand: pred (21, 2) pixels, its HandAnnotation, the image's (width, height).
        A prediction holding NaN or Infinity counts as wrong everywhere (NON_FINITE) and is
        counted in non_finite."""
        pred = np.asarray(pred, dtype=np.float64)
        if not np.isfinite(pred).all():
            self.non_finite += 1
            pred = np.full_like(pred, NON_FINITE)
        self.pred.append(pred)
        self.gt.append(hand.keypoints)
        self.visible.append(hand.visible)
        self.boxes.append(hand.box)
        self.sizes.append(image_size)
        self.views.append(hand_view(hand))
        self.directions.append(hand_direction(hand))

    def arrays(self) -> tuple[np.ndarray, ...]:
        """(pred, gt, visible, boxes, sizes) as arrays (float64; visible bool)."""
        return tuple(np.asarray(getattr(self, name), dtype=np.float64 if name != "visible" else bool)
                     for name in ("pred", "gt", "visible", "boxes", "sizes"))


def pck_by_group(records: KeypointRecords, groups: list, names: tuple[str, ...], threshold: float) -> dict:
    """{name: {"hands": n, "pck@T_box": PCK of the box}} for each of ``names`` that some
    recorded hands have as their entry of ``groups`` (one per hand); misses recorded as such
    count as wrong."""
    pred, gt, visible, boxes, _ = records.arrays()
    labels = np.asarray(groups)
    figures = {}
    for name in names:
        chosen = labels == name
        if chosen.any():
            figures[name] = {"hands": int(chosen.sum()), f"pck@{threshold:g}_box": metrics.box_pck(
                pred[chosen], gt[chosen], visible[chosen], boxes[chosen], threshold)}
    return figures


def landmark_report(records: KeypointRecords, threshold: float) -> dict:
    """Keypoint metrics of the gathered hands: counts, the paper's SSE / EPE / PCK, PCK of the
    box at ``threshold`` (also per view, palm or back, and per direction the hand points:
    pck_by_group), AUC, EPE in pixels, per-keypoint PCK
    and the PCK curve over pixels."""
    pred, gt, visible, boxes, sizes = records.arrays()
    thresholds = metrics.auc_thresholds()
    per_keypoint = metrics.per_keypoint_pck(pred, gt, visible, threshold, metrics.box_scale(boxes))
    return {
        "hands": int(len(pred)),
        "non_finite_predictions": records.non_finite,
        "visible_keypoints": int(visible.sum()),
        "paper": {
            "sse": metrics.paper_sse(pred, gt, visible, sizes),
            "epe_root_relative": metrics.paper_epe(pred, gt, visible, sizes),
            f"pck@{threshold:g}": metrics.paper_pck(pred, gt, visible, sizes, threshold),
            "normalised_by": "max(image width, image height)",
        },
        f"pck@{threshold:g}_box": metrics.box_pck(pred, gt, visible, boxes, threshold),
        "by_view": pck_by_group(records, records.views, VIEWS, threshold),
        "by_direction": pck_by_group(records, records.directions, DIRECTIONS, threshold),
        f"auc_pck_0_{metrics.AUC_MAX_PX:g}px": metrics.pck_auc(pred, gt, visible),
        "epe_px": metrics.epe_px(pred, gt, visible),
        f"per_keypoint_pck@{threshold:g}_box": dict(zip(KEYPOINT_NAMES, per_keypoint.tolist())),
        "pck_curve_px": {"thresholds": thresholds.tolist(),
                         "pck": metrics.pck_curve(pred, gt, visible, thresholds).tolist()},
    }
