"""Losses: visibility-weighted heatmap MSE and the detector's SSD losses."""

import numpy as np
import torch
import torch.nn.functional as F

from training.losses import (box_regression_loss, focal_loss, hard_negative_mining_loss,
                             heatmap_mse)


def test_heatmap_mse_ignores_keypoints_of_weight_zero():
    target = torch.zeros(2, 3, 8, 8)
    pred = torch.zeros(2, 3, 8, 8)
    pred[0, 1] = 100.0  # huge error on a keypoint that does not count
    pred[1, 2] = 0.5
    weights = torch.tensor([[1.0, 0.0, 1.0], [1.0, 1.0, 1.0]])
    # Per-keypoint MSE: only (1, 2) is non-zero (0.25); 5 weighted keypoints.
    np.testing.assert_allclose(float(heatmap_mse(pred, target, weights)), 0.25 / 5, rtol=1e-6)


def test_heatmap_mse_of_an_all_invisible_batch_is_zero_and_has_gradients():
    pred = torch.rand(1, 21, 4, 4, requires_grad=True)
    loss = heatmap_mse(pred, torch.zeros(1, 21, 4, 4), torch.zeros(1, 21))
    loss.backward()
    assert float(loss.detach()) == 0.0 and pred.grad is not None and float(pred.grad.abs().sum()) == 0.0


def test_hard_negative_mining_keeps_three_hardest_negatives_per_positive():
    logits = torch.tensor([[5.0, 4.0, 3.0, 2.0, 1.0, 0.0, -1.0, -2.0]])
    positive = torch.tensor([[False, False, False, False, False, False, False, True]])
    bce = F.binary_cross_entropy_with_logits(logits, positive.float(), reduction="none")[0]
    expected = bce[7] + bce[0] + bce[1] + bce[2]  # the positive + the 3 most confident negatives
    np.testing.assert_allclose(float(hard_negative_mining_loss(logits, positive, 3.0)),
                               float(expected), rtol=1e-6)


def test_hard_negative_mining_still_teaches_images_without_hands():
    logits = torch.tensor([[3.0, -1.0, 2.0, -4.0, 0.5]])
    positive = torch.zeros(1, 5, dtype=torch.bool)
    bce = F.binary_cross_entropy_with_logits(logits, positive.float(), reduction="none")[0]
    np.testing.assert_allclose(float(hard_negative_mining_loss(logits, positive, 3.0)),
                               float(bce[0] + bce[2] + bce[4]), rtol=1e-6)


def test_focal_loss_matches_its_formula():
    logits = torch.tensor([[2.0, -1.0, 0.3]])
    positive = torch.tensor([[True, False, False]])
    p = torch.sigmoid(logits)[0]
    expected = (0.25 * (1 - p[0]) ** 2 * -torch.log(p[0])
                + 0.75 * p[1] ** 2 * -torch.log(1 - p[1]) + 0.75 * p[2] ** 2 * -torch.log(1 - p[2]))
    np.testing.assert_allclose(float(focal_loss(logits, positive, 2.0, 0.25)), float(expected), rtol=1e-5)


def test_box_loss_counts_only_positive_anchors():
    deltas = torch.zeros(1, 3, 4)
    target = torch.tensor([[[0.5, 0.0, 0.0, 0.0], [9.0, 9.0, 9.0, 9.0], [2.0, 0.0, 0.0, 0.0]]])
    positive = torch.tensor([[True, False, True]])
    # smooth L1 (beta 1): 0.5 * 0.5^2 = 0.125 and 2 - 0.5 = 1.5; two positives.
    np.testing.assert_allclose(float(box_regression_loss(deltas, target, positive)), (0.125 + 1.5) / 2)


def test_heatmap_mse_foreground_weight_scales_errors_by_the_target():
    target = torch.zeros(1, 21, 4, 4)
    target[0, :, 1, 1] = 1.0
    pred = torch.zeros(1, 21, 4, 4)
    pred[0, :, 0, 0] = 0.5
    weights = torch.ones(1, 21)
    # Peak pixel: error 1 weighted 1 + 10 * 1; background pixel: 0.25 weighted 1.
    expected = (1.0 * 11.0 + 0.25) / 16
    np.testing.assert_allclose(float(heatmap_mse(pred, target, weights, 10.0)), expected, rtol=1e-6)
    np.testing.assert_allclose(float(heatmap_mse(pred, target, weights)), 1.25 / 16, rtol=1e-6)


def test_ignored_anchors_are_never_mined_as_negatives():
    logits = torch.tensor([[5.0, 4.0, 3.0, 2.0, 1.0, 0.0, -1.0, -2.0]])
    positive = torch.tensor([[False, False, False, False, False, False, False, True]])
    ignored = torch.tensor([[True, True, False, False, False, False, False, False]])
    bce = F.binary_cross_entropy_with_logits(logits, positive.float(), reduction="none")[0]
    expected = bce[7] + bce[2] + bce[3] + bce[4]
    np.testing.assert_allclose(float(hard_negative_mining_loss(logits, positive, 3.0, ignored)),
                               float(expected), rtol=1e-6)
    focal_all = focal_loss(logits, positive, 2.0, 0.25)
    focal_kept = focal_loss(logits, positive, 2.0, 0.25, ignored)
    assert float(focal_kept) < float(focal_all)
