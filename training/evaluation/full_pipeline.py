"""A whole runtime pipeline measured on labelled stills: the one implementation behind every
full-pipeline figure (training.evaluate's "pipeline" section, benchmarks/accuracy.py).

Every still is unrelated to the one before, so the pipeline is reset() and runs in full on
it, detector included, at its own operating point (for HandPipeline: the calibrated
thresholds in its files). A pipeline is anything with reset() and process(frame) ->
FrameResult (runtime.pipeline.HandPipeline, runtime.peer PeerPipeline). The hands it finds
are matched to the labelled hands by training.metrics.greedy_match on boxes (IoU >=
min_iou); a labelled hand without a match counts as wrong at every keypoint.
"""

from __future__ import annotations

import numpy as np

from runtime.errors import FastHandError, InputError
from runtime.pipeline import HandPipeline
from runtime.results import Hand
from training import metrics
from training.evaluation.landmarks import KeypointRecords, pck_by_group
from training.evaluation.model_files import ModelFiles
from training.hand_direction import DIRECTIONS
from training.hand_view import VIEWS
from training.sample import HandAnnotation

MISSED = 1e6
"""Predicted coordinate of every keypoint of a hand the pipeline missed: counts as wrong."""
MATCH_IOU = 0.3
"""Least box IoU of a found hand with a labelled hand to be its match."""
MAX_HANDS = 2
"""Most hands the pipeline finds per still."""


def matched_landmarks(hands: list[HandAnnotation], found: list[Hand], min_iou: float) -> list[np.ndarray | None]:
    """For each labelled hand, the (21, 2) float64 landmarks of the found hand greedy_match gives it, or None."""
    boxes = np.array([h.box for h in found], dtype=np.float64).reshape(-1, 4)
    matches = metrics.greedy_match([h.box for h in hands], boxes, min_iou)
    return [None if m is None else found[m].landmarks[:, :2].astype(np.float64) for m in matches]


def record_found(records: KeypointRecords, hands: list[HandAnnotation], found: list[Hand],
                 image_size: tuple[int, int], min_iou: float) -> None:
    """Add each labelled hand to records with its matched landmarks (MISSED everywhere when
    unmatched), and the frame's count of found hands that match none to records.false_hands.

    found: the runtime hands (box (4,), landmarks (21, 3)); image_size: (width, height).
    """
    matched = matched_landmarks(hands, found, min_iou)
    for hand, pred in zip(hands, matched):
        records.add(np.full((21, 2), MISSED) if pred is None else pred, hand, image_size)
    records.false_hands.append(len(found) - sum(pred is not None for pred in matched))


def record_process(pipeline, image: np.ndarray, hands: list[HandAnnotation], records: KeypointRecords,
                   min_iou: float) -> None:
    """One pipeline.process call on image (HxWx3 uint8 BGR); its hands matched to the labelled ones into records."""
    record_found(records, hands, pipeline.process(image).hands, (image.shape[1], image.shape[0]), min_iou)


def record_still(pipeline, image: np.ndarray, hands: list[HandAnnotation], records: KeypointRecords,
                 min_iou: float) -> None:
    """The pipeline reset, then record_process: the whole pipeline on one unrelated still."""
    pipeline.reset()
    record_process(pipeline, image, hands, records, min_iou)


def found_score(records: KeypointRecords, threshold: float = metrics.PAPER_SIGMA) -> dict:
    """Headline metrics of the recorded hands: hands, hands found, recall, PCK of the labelled
    box and the paper's PCK of the image at ``threshold``, AUC over 0..30 px (misses count as
    wrong in these three) and EPE in pixels over the found hands; None where there is no hand;
    by_view / by_direction: PCK of the box per view of the hand and per direction it points
    (pck_by_group, misses wrong; {} without hands).
    With false-hand counts (a pipeline's frames) also frames, frames_with_false_hand (share of
    frames with a reported hand that matches no labelled one) and false_hands_per_frame."""
    pck = f"pck@{threshold:g}"
    auc = f"auc_pck_0_{metrics.AUC_MAX_PX:g}px"
    false = np.asarray(records.false_hands, dtype=np.float64)
    frames = {"frames": int(false.size), "frames_with_false_hand": float((false > 0).mean()) if false.size else None,
              "false_hands_per_frame": float(false.mean()) if false.size else None}
    if not records.pred:
        return {"hands": 0, "hands_found": 0, "recall": None, f"{pck}_box": None, f"paper_{pck}": None,
                auc: None, "epe_px_found_hands": None, "by_view": {}, "by_direction": {}, **frames}
    pred, gt, visible, boxes, sizes = records.arrays()
    found = np.all(pred < MISSED, axis=(1, 2))
    return {**frames,
        "hands": int(len(pred)),
        "hands_found": int(found.sum()),
        "recall": float(found.mean()),
        f"{pck}_box": metrics.box_pck(pred, gt, visible, boxes, threshold),
        f"paper_{pck}": metrics.paper_pck(pred, gt, visible, sizes, threshold),
        auc: metrics.pck_auc(pred, gt, visible),
        "epe_px_found_hands": metrics.epe_px(pred[found], gt[found], visible[found]) if found.any() else None,
        "by_view": pck_by_group(records, records.views, VIEWS, threshold),
        "by_direction": pck_by_group(records, records.directions, DIRECTIONS, threshold),
    }


def open_hand_pipeline(files: ModelFiles, provider: str, max_hands: int = MAX_HANDS) -> HandPipeline:
    """FastHand's runtime pipeline on the two files, at the operating point they carry; InputError when unusable."""
    try:
        return HandPipeline(detector_path=files.detector, landmarks_path=files.landmarks, provider=provider,
                            max_hands=max_hands)
    except FastHandError as exc:
        raise InputError(str(exc)) from None


def pipeline_section(records: KeypointRecords, pipeline: HandPipeline, min_iou: float,
                     threshold: float = metrics.PAPER_SIGMA) -> dict:
    """found_score of the records, with the operating point the pipeline ran at and the match IoU."""
    return {**found_score(records, threshold), "detection_threshold": pipeline.detection_threshold,
            "tracking_confidence": pipeline.tracking_confidence, "match_iou": min_iou}
