"""Box arithmetic on (N, 4) x1, y1, x2, y2 arrays: IoU, overlap tests and non-maximum suppression."""

from __future__ import annotations

import numpy as np


def box_area(boxes: np.ndarray) -> np.ndarray:
    """(N, 4) boxes -> (N,) areas (0 for degenerate boxes), float64."""
    b = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    return np.clip(b[:, 2] - b[:, 0], 0, None) * np.clip(b[:, 3] - b[:, 1], 0, None)


def box_iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Intersection over union of every pair: (N, 4), (M, 4) -> (N, M) float64 in [0, 1]."""
    a = np.asarray(a, dtype=np.float64).reshape(-1, 4)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 4)
    lo = np.maximum(a[:, None, :2], b[None, :, :2])
    hi = np.minimum(a[:, None, 2:], b[None, :, 2:])
    inter = np.prod(np.clip(hi - lo, 0, None), axis=2)
    union = box_area(a)[:, None] + box_area(b)[None, :] - inter
    return np.divide(inter, union, out=np.zeros_like(inter), where=union > 0)


def overlaps_any(box: np.ndarray, boxes, iou_threshold: float) -> bool:
    """True when box (4,) overlaps one of boxes (M, 4; M may be 0) by IoU > iou_threshold."""
    boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    return bool(len(boxes)) and bool(box_iou(box, boxes).max() > iou_threshold)


def centre_in_any(box: np.ndarray, boxes) -> bool:
    """True when the centre of box (4,) lies in one of boxes (M, 4; M may be 0), edges included."""
    boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    cx, cy = (box[0] + box[2]) / 2, (box[1] + box[3]) / 2
    return bool(((boxes[:, 0] <= cx) & (cx <= boxes[:, 2]) & (boxes[:, 1] <= cy) & (cy <= boxes[:, 3])).any())


def nms(boxes: np.ndarray, scores: np.ndarray, iou_threshold: float, max_keep: int | None = None) -> np.ndarray:
    """Greedy non-maximum suppression.

    boxes (N, 4), scores (N,). A box is dropped when its IoU with a higher-scoring kept
    box exceeds iou_threshold. Returns the kept indices (K,) int64, best score first,
    at most max_keep of them.
    """
    boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    order = np.argsort(-np.asarray(scores, dtype=np.float64).reshape(-1), kind="stable")
    keep: list[int] = []
    limit = len(order) if max_keep is None else max_keep
    while order.size and len(keep) < limit:
        best = order[0]
        keep.append(int(best))
        rest = order[1:]
        overlap = box_iou(boxes[best], boxes[rest])[0]
        order = rest[overlap <= iou_threshold]
    return np.asarray(keep, dtype=np.int64)
