"""Box arithmetic on (N, 4) x1, y1, x2, y2 arrays: IoU, overlap tests and non-maximum suppression."""

from __future__ import annotations

import numpy as np


def box_area(boxes: np.ndarray) -> np.ndarray:
    """(N, 4) boxes -> (N,) areas (0 for degenerate boxes), float64."""
    b = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    return np.maximum(b[:, 2] - b[:, 0], 0.0) * np.maximum(b[:, 3] - b[:, 1], 0.0)


def box_iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Intersection over union of every pair: (N, 4), (M, 4) -> (N, M) float64 in [0, 1]."""
    a = np.asarray(a, dtype=np.float64).reshape(-1, 4)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 4)
    lo = np.maximum(a[:, None, :2], b[None, :, :2])
    hi = np.minimum(a[:, None, 2:], b[None, :, 2:])
    inter = np.prod(np.maximum(hi - lo, 0.0), axis=2)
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


def hand_box(points: np.ndarray, margin: float, frame_size: tuple[int, int] | None = None) -> np.ndarray:
    """The box of a hand's points grown by ``margin`` of its width / height on each side: the
    framing the networks are trained with and the tracker crops with (docs/design.md).

    points: (N, 2+) x, y in pixels (N >= 1; further columns are ignored); frame_size:
    (width, height) to clip the box to the frame, whose pixels cover [-0.5, W - 0.5] x
    [-0.5, H - 0.5] (pixel centres are integers). Returns (4,) float32 x1, y1, x2, y2; it
    is empty (x2 <= x1 or y2 <= y1) when the points lie wholly outside the frame.
    """
    xy = np.asarray(points, dtype=np.float64)[:, :2]
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    grow = (hi - lo) * margin
    lo, hi = lo - grow, hi + grow
    if frame_size is not None:
        limit = np.array(frame_size, dtype=np.float64) - 0.5
        lo, hi = np.minimum(np.maximum(lo, -0.5), limit), np.minimum(np.maximum(hi, -0.5), limit)
    return np.concatenate([lo, hi]).astype(np.float32)
