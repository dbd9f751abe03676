"""Keypoint and detector metrics in plain numpy.

Keypoint arrays: pred and gt (N, K, 2) float pixels of the original image, visible (N, K)
bool; only visible (labelled) keypoints count. Every PCK is the mean over keypoints of
the per-keypoint fraction of samples within the threshold (keypoints never visible are
left out of that mean), as in the FastHand paper's PCK_sigma.

The paper's metrics normalise by ``max(w, h)`` of the ORIGINAL image (``image_sizes``
(N, 2) width, height):

* SSE = mean over samples of sum_i ((y_i - y^_i) / max(w, h))^2;
* EPE = mean over samples and keypoints of || ((y_i - y_0) - (y^_i - y^_0)) / max(w, h) ||,
  root-relative with keypoint 0 (wrist) the root (its own term is 0 but counts in the
  mean, as in the formula); samples whose wrist is not visible are left out;
* PCK_sigma: a keypoint is correct when || y_i - y^_i || / max(w, h) <= sigma (0.2).

Community metrics: PCK@0.2 normalised by max(w, h) of the ground-truth hand box, the area
under the PCK curve over 0..30 px (20 thresholds, trapezoid rule, divided by 30), and the
mean end-point error in pixels.
"""

from __future__ import annotations

import numpy as np

from runtime.boxes import box_iou as pairwise_iou

PAPER_SIGMA = 0.2
AUC_MAX_PX = 30.0
AUC_STEPS = 20


def _check(pred, gt, visible) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    pred = np.asarray(pred, dtype=np.float64)
    gt = np.asarray(gt, dtype=np.float64)
    visible = np.asarray(visible, dtype=bool)
    if pred.shape != gt.shape or pred.ndim != 3 or pred.shape[2] != 2 or visible.shape != pred.shape[:2]:
        raise ValueError(f"expected pred and gt (N, K, 2) and visible (N, K); "
                         f"got {pred.shape}, {gt.shape}, {visible.shape}")
    return pred, gt, visible


def image_scale(image_sizes) -> np.ndarray:
    """(N, 2) width, height -> (N,) max(w, h) float64."""
    sizes = np.asarray(image_sizes, dtype=np.float64).reshape(-1, 2)
    return sizes.max(axis=1)


def box_scale(boxes) -> np.ndarray:
    """(N, 4) x1, y1, x2, y2 -> (N,) max(box width, box height) float64."""
    boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    return np.maximum(boxes[:, 2] - boxes[:, 0], boxes[:, 3] - boxes[:, 1])


def distances(pred, gt, visible) -> np.ndarray:
    """(N, K) float64 Euclidean pixel distance, NaN where the keypoint is not visible."""
    pred, gt, visible = _check(pred, gt, visible)
    d = np.linalg.norm(pred - gt, axis=2)
    return np.where(visible, d, np.nan)


def per_keypoint_pck(pred, gt, visible, threshold, scale=None) -> np.ndarray:
    """(K,) fraction of samples whose keypoint k lies within threshold (NaN where never visible).

    With ``scale`` (N,), distances are divided by it first (threshold is then a fraction);
    without, threshold is in pixels.
    """
    d = distances(pred, gt, visible)
    if scale is not None:
        d = d / np.asarray(scale, dtype=np.float64).reshape(-1, 1)
    correct = np.where(np.isnan(d), np.nan, d <= threshold)
    counts = (~np.isnan(d)).sum(axis=0)
    with np.errstate(invalid="ignore"):
        return np.where(counts > 0, np.nansum(correct, axis=0) / np.maximum(counts, 1), np.nan)


def pck(pred, gt, visible, threshold, scale=None) -> float:
    """Mean over keypoints of per_keypoint_pck (see there); NaN if nothing is visible."""
    values = per_keypoint_pck(pred, gt, visible, threshold, scale)
    return float(np.nanmean(values)) if np.isfinite(values).any() else float("nan")


def paper_sse(pred, gt, visible, image_sizes) -> float:
    """The paper's SSE: mean over samples of the sum of squared image-normalised errors."""
    pred, gt, visible = _check(pred, gt, visible)
    scale = image_scale(image_sizes).reshape(-1, 1, 1)
    squared = (((pred - gt) / scale) ** 2).sum(axis=2)
    return float(np.where(visible, squared, 0.0).sum(axis=1).mean())


def paper_epe(pred, gt, visible, image_sizes, root: int = 0) -> float:
    """The paper's root-relative EPE normalised by max(w, h) of the image (see module docstring)."""
    pred, gt, visible = _check(pred, gt, visible)
    scale = image_scale(image_sizes).reshape(-1, 1, 1)
    relative = ((gt - gt[:, root:root + 1]) - (pred - pred[:, root:root + 1])) / scale
    mask = visible & visible[:, root:root + 1]
    if not mask.any():
        return float("nan")
    return float(np.linalg.norm(relative, axis=2)[mask].mean())


def paper_pck(pred, gt, visible, image_sizes, sigma: float = PAPER_SIGMA) -> float:
    """The paper's PCK_sigma: errors divided by max(w, h) of the image, threshold sigma."""
    return pck(pred, gt, visible, sigma, image_scale(image_sizes))


def box_pck(pred, gt, visible, boxes, threshold: float = PAPER_SIGMA) -> float:
    """PCK@threshold with errors divided by max(w, h) of each ground-truth hand box (N, 4)."""
    return pck(pred, gt, visible, threshold, box_scale(boxes))


def epe_px(pred, gt, visible) -> float:
    """Mean pixel distance over all visible keypoints of all samples."""
    d = distances(pred, gt, visible)
    return float(np.nanmean(d)) if np.isfinite(d).any() else float("nan")


def auc_thresholds(max_px: float = AUC_MAX_PX, steps: int = AUC_STEPS) -> np.ndarray:
    """(steps,) pixel thresholds evenly spaced over [0, max_px]."""
    return np.linspace(0.0, max_px, steps)


def pck_curve(pred, gt, visible, thresholds_px) -> np.ndarray:
    """(T,) PCK at each pixel threshold."""
    return np.array([pck(pred, gt, visible, t) for t in np.asarray(thresholds_px, dtype=np.float64)])


def pck_auc(pred, gt, visible, max_px: float = AUC_MAX_PX, steps: int = AUC_STEPS) -> float:
    """Area under the PCK curve over 0..max_px px (trapezoid rule), divided by max_px: in [0, 1]."""
    thresholds = auc_thresholds(max_px, steps)
    curve = pck_curve(pred, gt, visible, thresholds)
    return float(np.trapezoid(curve, thresholds) / max_px)


def box_iou(box, boxes) -> np.ndarray:
    """IoU of one box (4,) x1, y1, x2, y2 with boxes (M, 4) -> (M,) float64 (runtime.boxes.box_iou)."""
    return pairwise_iou(box, boxes)[0]


def match_image(detections, truths, iou_threshold: float = 0.5) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Greedy VOC matching in one image: each detection, highest score first, takes the
    unmatched ground-truth box of highest IoU if that IoU >= iou_threshold.

    detections: (D, 5) x1, y1, x2, y2, score; truths: (G, 4) boxes. Returns (scores (D,) in
    that order, is_true_positive (D,) bool, found (G,) bool: each box taken by a detection).
    """
    dets = np.asarray(detections, dtype=np.float64).reshape(-1, 5)
    gts = np.asarray(truths, dtype=np.float64).reshape(-1, 4)
    dets = dets[np.argsort(-dets[:, 4], kind="stable")]
    taken = np.zeros(len(gts), dtype=bool)
    hits = np.zeros(len(dets), dtype=bool)
    if len(gts):
        for k, det in enumerate(dets):
            ious = np.where(taken, -1.0, box_iou(det[:4], gts))
            best = int(np.argmax(ious))
            if ious[best] >= iou_threshold:
                taken[best] = hits[k] = True
    return dets[:, 4], hits, taken


def match_detections(detections, ground_truth, iou_threshold: float = 0.5):
    """Greedy VOC matching over images (match_image in each).

    detections: per image a (D, 5) array of x1, y1, x2, y2, score; ground_truth: per image
    a (G, 4) array of boxes.
    Returns (scores (D_total,), is_true_positive (D_total,) bool, number of ground-truth boxes).
    """
    if len(detections) != len(ground_truth):
        raise ValueError(f"{len(detections)} images of detections but {len(ground_truth)} of ground truth")
    matched = [match_image(dets, gts, iou_threshold) for dets, gts in zip(detections, ground_truth)]
    scores = np.concatenate([m[0] for m in matched]) if matched else np.zeros(0)
    hits = np.concatenate([m[1] for m in matched]) if matched else np.zeros(0, dtype=bool)
    return scores.astype(np.float64), hits.astype(bool), int(sum(len(m[2]) for m in matched))


def average_precision(detections, ground_truth, iou_threshold: float = 0.5) -> float:
    """VOC-style AP (all-point interpolation) of detections against ground truth (see match_detections).

    Returns NaN when there is no ground-truth box.
    """
    scores, hits, total = match_detections(detections, ground_truth, iou_threshold)
    if total == 0:
        return float("nan")
    order = np.argsort(-scores, kind="stable")
    tp = np.cumsum(hits[order])
    fp = np.cumsum(~hits[order])
    recall = tp / total
    precision = tp / np.maximum(tp + fp, 1)
    mrec = np.concatenate([[0.0], recall, [1.0]])
    mpre = np.concatenate([[0.0], precision, [0.0]])
    mpre = np.maximum.accumulate(mpre[::-1])[::-1]
    steps = np.nonzero(mrec[1:] != mrec[:-1])[0]
    return float(np.sum((mrec[steps + 1] - mrec[steps]) * mpre[steps + 1]))


def found_truths(detections, ground_truth, score_threshold: float, iou_threshold: float = 0.5) -> list[np.ndarray]:
    """Per image, (G,) bool: which ground-truth boxes a detection scoring >= score_threshold
    matches (match_image among those detections)."""
    if len(detections) != len(ground_truth):
        raise ValueError(f"{len(detections)} images of detections but {len(ground_truth)} of ground truth")
    found = []
    for dets, gts in zip(detections, ground_truth):
        dets = np.asarray(dets, dtype=np.float64).reshape(-1, 5)
        found.append(match_image(dets[dets[:, 4] >= score_threshold], gts, iou_threshold)[2])
    return found


def recall_at(detections, ground_truth, score_threshold: float, iou_threshold: float = 0.5) -> float:
    """Fraction of ground-truth boxes matched by a detection scoring >= score_threshold (NaN if none)."""
    found = found_truths(detections, ground_truth, score_threshold, iou_threshold)
    flat = np.concatenate(found) if found else np.zeros(0, dtype=bool)
    return float(flat.mean()) if len(flat) else float("nan")


def greedy_match(gt_boxes, boxes, iou_threshold: float = 0.5) -> list:
    """Match each ground-truth box, in order, to the unused box overlapping it most.

    gt_boxes: (G, 4) and boxes: (N, 4) x1, y1, x2, y2. Returns G entries: the index into
    boxes of the match (IoU >= iou_threshold), or None where no unused box overlaps enough.
    """
    boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    taken = np.zeros(len(boxes), dtype=bool)
    matches = []
    for gt in np.asarray(gt_boxes, dtype=np.float64).reshape(-1, 4):
        ious = np.where(taken, -1.0, box_iou(gt, boxes)) if len(boxes) else np.zeros(0)
        best = int(np.argmax(ious)) if len(ious) else -1
        if best >= 0 and ious[best] >= iou_threshold:
            taken[best] = True
            matches.append(best)
        else:
            matches.append(None)
    return matches


def false_positives(detections, ground_truth, score_threshold: float,
                    iou_threshold: float = 0.5) -> np.ndarray:
    """Per frame, the detections scoring >= score_threshold that match no ground-truth box.

    detections: per frame (D, 5) x1, y1, x2, y2, score; ground_truth: per frame (G, 4).
    Boxes are matched greedily (greedy_match), best-scoring detections offered first.
    Returns (frames,) int64 counts.
    """
    counts = []
    for found, truth in zip(detections, ground_truth):
        found = np.asarray(found, dtype=np.float64).reshape(-1, 5)
        found = found[found[:, 4] >= score_threshold]
        found = found[np.argsort(-found[:, 4], kind="stable")]
        matched = sum(m is not None for m in greedy_match(truth, found[:, :4], iou_threshold))
        counts.append(len(found) - matched)
    return np.asarray(counts, dtype=np.int64)
