"""IoU, overlap tests and non-maximum suppression."""

import numpy as np

from runtime.boxes import box_iou, centre_in_any, nms, overlaps_any
from runtime.detector import decode_detections
from runtime.letterbox import fit_letterbox


def test_iou_of_known_pairs():
    a = np.array([[0, 0, 10, 10], [0, 0, 10, 10], [0, 0, 10, 10]], dtype=float)
    b = np.array([[0, 0, 10, 10], [5, 0, 15, 10], [20, 20, 30, 30]], dtype=float)
    iou = box_iou(a, b)
    assert iou.shape == (3, 3)
    assert np.allclose(np.diag(iou), [1.0, 50 / 150, 0.0])
    assert box_iou(np.array([[0, 0, 0, 0]]), np.array([[0, 0, 0, 0]]))[0, 0] == 0.0


def test_nms_keeps_the_best_of_each_cluster():
    boxes = np.array([[0, 0, 10, 10], [1, 1, 11, 11], [50, 50, 60, 60], [51, 50, 61, 60], [0, 0, 10, 9]], float)
    scores = np.array([0.9, 0.95, 0.5, 0.7, 0.3])
    keep = nms(boxes, scores, iou_threshold=0.45)
    assert keep.tolist() == [1, 3]
    assert nms(boxes, scores, 0.45, max_keep=1).tolist() == [1]
    assert nms(boxes, scores, iou_threshold=1.0).tolist() == [1, 0, 3, 2, 4]
    assert nms(np.zeros((0, 4)), np.zeros(0), 0.5).tolist() == []


def test_nms_matches_a_brute_force_reference():
    rng = np.random.default_rng(0)
    xy = rng.uniform(0, 100, (60, 2))
    boxes = np.hstack([xy, xy + rng.uniform(5, 30, (60, 2))])
    scores = rng.uniform(size=60)
    order = np.argsort(-scores)
    expected = []
    for i in order:
        if all(box_iou(boxes[i], boxes[j])[0, 0] <= 0.3 for j in expected):
            expected.append(i)
    assert nms(boxes, scores, 0.3).tolist() == expected


def test_decode_detections_thresholds_sorts_and_limits():
    lb = fit_letterbox(640, 480, 256, 256)
    boxes = np.array([[0.1, 0.2, 0.3, 0.4], [0.11, 0.2, 0.31, 0.4], [0.6, 0.5, 0.8, 0.7],
                      [0.5, 0.5, 0.5, 0.6], [0.0, 0.0, 0.05, 0.05]], np.float32)
    scores = np.array([0.8, 0.9, 0.6, 0.99, 0.2], np.float32)
    found = decode_detections(boxes, scores, lb, score_threshold=0.5, nms_iou=0.45, max_detections=5)
    assert [round(d.score, 2) for d in found] == [0.9, 0.6]
    assert all(d.box.shape == (4,) and d.box.dtype == np.float32 for d in found)
    assert found[0].box[0] < found[0].box[2] and found[0].box[1] < found[0].box[3]
    assert len(decode_detections(boxes, scores, lb, 0.5, 0.45, max_detections=1)) == 1


def test_overlaps_any_and_centre_in_any():
    box = np.array([0.0, 0.0, 10.0, 10.0])
    assert not overlaps_any(box, [], 0.5) and not centre_in_any(box, np.zeros((0, 4)))
    assert overlaps_any(box, [[1, 1, 11, 11], [50, 50, 60, 60]], 0.5)
    assert not overlaps_any(box, [[5, 0, 15, 10]], 0.5)  # IoU 1/3
    assert centre_in_any(box, [[5, 5, 20, 20]])  # the centre (5, 5) on the edge counts
    assert not centre_in_any(box, [[5.5, 0, 20, 20]])
