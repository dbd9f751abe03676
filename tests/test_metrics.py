"""Metrics against values worked out by hand."""

import numpy as np
import pytest

from training import metrics


def _two_samples():
    """Two samples of 2 keypoints; image 100x50 (scale 100) and 40x80 (scale 80)."""
    gt = np.array([[[0.0, 0.0], [10.0, 0.0]], [[0.0, 0.0], [0.0, 10.0]]])
    pred = np.array([[[3.0, 4.0], [10.0, 0.0]], [[0.0, 0.0], [0.0, 26.0]]])
    visible = np.ones((2, 2), dtype=bool)
    sizes = np.array([[100, 50], [40, 80]])
    return pred, gt, visible, sizes


def test_paper_sse():
    pred, gt, visible, sizes = _two_samples()
    # sample 0: (3/100)^2 + (4/100)^2 = 0.0025; sample 1: (16/80)^2 = 0.04; mean 0.02125
    assert metrics.paper_sse(pred, gt, visible, sizes) == pytest.approx(0.02125)


def test_paper_epe_is_root_relative():
    pred, gt, visible, sizes = _two_samples()
    # sample 0: root offset (3,4) -> joint 1 relative error |(10,0)-(7,-4)| = 5 -> 0.05; root term 0
    # sample 1: joint 1 relative error 16 -> 0.2; mean over 4 (sample, joint) pairs = 0.0625
    assert metrics.paper_epe(pred, gt, visible, sizes) == pytest.approx(0.0625)
    shifted = pred + np.array([7.0, -2.0])  # a global shift costs nothing root-relative
    assert metrics.paper_epe(shifted, gt, visible, sizes) == pytest.approx(0.0625)


def test_paper_pck_uses_image_scale():
    pred, gt, visible, sizes = _two_samples()
    # normalised errors: s0 = [0.05, 0], s1 = [0, 0.2]; at sigma 0.1: joint 0 2/2, joint 1 1/2 -> 0.75
    assert metrics.paper_pck(pred, gt, visible, sizes, sigma=0.1) == pytest.approx(0.75)
    assert metrics.paper_pck(pred, gt, visible, sizes, sigma=0.2) == pytest.approx(1.0)


def test_box_pck_and_per_keypoint():
    pred, gt, visible, _ = _two_samples()
    boxes = np.array([[0, 0, 20, 10], [0, 0, 5, 50]])  # scales 20 and 50
    # normalised: s0 = [5/20=0.25, 0], s1 = [0, 16/50=0.32]
    # at 0.2: joint 0 1/2, joint 1 1/2 -> 0.5; at 0.3: joint 0 2/2, joint 1 1/2 -> 0.75
    assert metrics.box_pck(pred, gt, visible, boxes) == pytest.approx(0.5)
    assert metrics.box_pck(pred, gt, visible, boxes, 0.3) == pytest.approx(0.75)
    np.testing.assert_allclose(metrics.per_keypoint_pck(pred, gt, visible, 5.0), [1.0, 0.5])


def test_invisible_keypoints_do_not_count():
    pred, gt, visible, sizes = _two_samples()
    visible[1, 1] = False  # drop the 16 px error
    assert metrics.epe_px(pred, gt, visible) == pytest.approx(5.0 / 3)
    assert metrics.paper_sse(pred, gt, visible, sizes) == pytest.approx(0.0025 / 2)
    np.testing.assert_allclose(metrics.per_keypoint_pck(pred, gt, visible, 1.0), [0.5, 1.0])
    visible[:, 1] = False
    assert np.isnan(metrics.per_keypoint_pck(pred, gt, visible, 1.0)[1])
    assert metrics.pck(pred, gt, visible, 1.0) == pytest.approx(0.5)


def test_epe_px_and_auc():
    pred, gt, visible, _ = _two_samples()
    assert metrics.epe_px(pred, gt, visible) == pytest.approx((5 + 0 + 0 + 16) / 4)
    # errors 0, 0, 5, 16 px, each keypoint's own curve: joint 0 = 0.5 + 0.5 [5 <= t], joint 1 = 0.5 + 0.5 [16 <= t]
    thresholds = metrics.auc_thresholds()
    assert thresholds[0] == 0 and thresholds[-1] == 30 and len(thresholds) == 20
    curve = metrics.pck_curve(pred, gt, visible, thresholds)
    expected = 0.5 + 0.25 * (thresholds >= 5) + 0.25 * (thresholds >= 16)
    np.testing.assert_allclose(curve, expected)
    assert metrics.pck_auc(pred, gt, visible) == pytest.approx(np.trapezoid(expected, thresholds) / 30)
    perfect = metrics.pck_auc(gt, gt, visible)
    assert perfect == pytest.approx(1.0)


def test_box_iou():
    ious = metrics.box_iou([0, 0, 10, 10], [[0, 0, 10, 10], [5, 0, 15, 10], [20, 20, 30, 30]])
    np.testing.assert_allclose(ious, [1.0, 50 / 150, 0.0])


def test_average_precision_all_point_interpolation():
    gt = [np.array([[0, 0, 10, 10], [20, 20, 30, 30]]), np.array([[0, 0, 10, 10]])]
    dets = [
        np.array([[0, 0, 10, 10, 0.9], [0, 0, 10, 10, 0.8], [50, 50, 60, 60, 0.6]]),  # TP, duplicate FP, FP
        np.array([[1, 1, 10, 10, 0.7]]),  # TP (IoU 0.81)
    ]
    # ranked: 0.9 TP, 0.8 FP, 0.7 TP, 0.6 FP; 3 GT boxes
    # recall 1/3 at precision 1, 2/3 at precision 2/3 -> AP = 1/3 * 1 + 1/3 * 2/3 = 5/9
    assert metrics.average_precision(dets, gt) == pytest.approx(5 / 9)
    assert metrics.recall_at(dets, gt, score_threshold=0.75) == pytest.approx(1 / 3)
    assert metrics.recall_at(dets, gt, score_threshold=0.5) == pytest.approx(2 / 3)
    assert metrics.average_precision([np.array([[0, 0, 10, 10, 1.0]])], [np.array([[0, 0, 10, 10]])]) == 1.0
    assert np.isnan(metrics.average_precision([np.zeros((0, 5))], [np.zeros((0, 4))]))


def test_shape_mismatch_is_a_clear_error():
    with pytest.raises(ValueError, match="expected pred and gt"):
        metrics.epe_px(np.zeros((2, 21, 2)), np.zeros((2, 20, 2)), np.ones((2, 21), bool))


def test_paper_epe_skips_samples_without_a_visible_wrist():
    pred, gt, visible, sizes = _two_samples()
    visible[0, 0] = False  # sample 0 has no root: only sample 1 counts, (0 + 16/80) / 2
    assert metrics.paper_epe(pred, gt, visible, sizes) == pytest.approx(0.1)


def test_greedy_match_takes_each_box_once_and_respects_the_iou_threshold():
    from training.metrics import greedy_match
    gt = [[0, 0, 10, 10], [0, 0, 10, 10], [50, 50, 60, 60]]
    boxes = [[1, 1, 10, 10], [40, 40, 45, 45]]
    assert greedy_match(gt, boxes, 0.5) == [0, None, None]
    assert greedy_match(gt, [], 0.5) == [None, None, None]


def test_false_positives_count_detections_on_no_hand_above_the_threshold():
    truths = [np.array([[0.0, 0.0, 10.0, 10.0]]), np.zeros((0, 4))]
    detections = [np.array([[0.0, 0.0, 10.0, 10.0, 0.9],     # the hand
                            [0.5, 0.5, 10.0, 10.0, 0.8],     # a duplicate of it
                            [50.0, 50.0, 60.0, 60.0, 0.2]]),  # below the threshold
                  np.array([[5.0, 5.0, 9.0, 9.0, 0.6]])]      # on a background
    np.testing.assert_array_equal(metrics.false_positives(detections, truths, 0.5), [1, 1])
    np.testing.assert_array_equal(metrics.false_positives(detections, truths, 0.1), [2, 1])
