"""Loss functions of the landmark network (heatmap MSE) and the detector (SSD losses)."""

from __future__ import annotations

import torch
import torch.nn.functional as F


def heatmap_mse(pred: torch.Tensor, target: torch.Tensor, weights: torch.Tensor,
                foreground_weight: float = 0.0) -> torch.Tensor:
    """Visibility-weighted mean squared error between heatmaps.

    pred, target: (B, K, H, W) float. weights: (B, K) float, one weight per keypoint
    (0 removes a keypoint from the loss). foreground_weight: each pixel's squared error
    is multiplied by ``1 + foreground_weight * target``, so the few pixels around a peak
    are not drowned by thousands of background pixels (0: plain MSE). Returns a scalar:
    the weighted per-pixel squared error averaged over the heatmap, weighted by
    keypoint, divided by the sum of weights (at least 1), so a batch whose keypoints are
    all invisible gives 0.
    """
    target = target.float()
    squared = (pred.float() - target).pow(2)
    if foreground_weight:
        squared = squared * (1.0 + foreground_weight * target)
    per_keypoint = squared.mean(dim=(-2, -1))
    return (per_keypoint * weights).sum() / weights.sum().clamp(min=1.0)


def box_regression_loss(deltas: torch.Tensor, target_deltas: torch.Tensor,
                        positive: torch.Tensor) -> torch.Tensor:
    """Smooth-L1 (beta 1) on encoded box deltas of positive anchors.

    deltas, target_deltas: (B, N, 4) float; positive: (B, N) bool. Returns the loss summed
    over positive anchors and coordinates, divided by the number of positives (at least 1).
    """
    loss = F.smooth_l1_loss(deltas.float()[positive], target_deltas.float()[positive],
                            reduction="sum", beta=1.0)
    return loss / positive.sum().clamp(min=1)


def hard_negative_mining_loss(logits: torch.Tensor, positive: torch.Tensor,
                              neg_pos_ratio: float = 3.0,
                              ignored: torch.Tensor | None = None) -> torch.Tensor:
    """Binary cross-entropy over positives and the hardest negatives (SSD).

    logits: (B, N) float hand logits; positive: (B, N) bool; ignored: optional (B, N)
    bool anchors that are never negatives. In every image the negatives with the largest
    loss are kept, ``neg_pos_ratio`` per positive and at least ``neg_pos_ratio`` (so
    images without hands still teach "no hand"). Returns the summed loss divided by the
    number of positives in the batch (at least 1).
    """
    logits = logits.float()
    bce = F.binary_cross_entropy_with_logits(logits, positive.float(), reduction="none")
    not_negative = positive if ignored is None else positive | ignored
    negative_loss = bce.masked_fill(not_negative, float("-inf"))
    num_pos = positive.sum(dim=1, keepdim=True)
    num_neg = (num_pos.clamp(min=1) * neg_pos_ratio).long()
    num_neg = torch.minimum(num_neg, (~not_negative).sum(dim=1, keepdim=True))
    rank = negative_loss.argsort(dim=1, descending=True).argsort(dim=1)
    hard_negative = rank < num_neg
    selected = positive | hard_negative
    return bce[selected].sum() / positive.sum().clamp(min=1)


def focal_loss(logits: torch.Tensor, positive: torch.Tensor, gamma: float = 2.0,
               alpha: float = 0.25, ignored: torch.Tensor | None = None) -> torch.Tensor:
    """Sigmoid focal loss (Lin et al.) over all anchors but the ignored ones.

    logits: (B, N) float; positive: (B, N) bool; ignored: optional (B, N) bool. Returns
    the summed loss divided by the number of positives (at least 1).
    """
    logits = logits.float()
    target = positive.float()
    bce = F.binary_cross_entropy_with_logits(logits, target, reduction="none")
    prob = torch.sigmoid(logits)
    p_true = prob * target + (1.0 - prob) * (1.0 - target)
    alpha_t = alpha * target + (1.0 - alpha) * (1.0 - target)
    loss = alpha_t * (1.0 - p_true).pow(gamma) * bce
    if ignored is not None:
        loss = loss.masked_fill(ignored, 0.0)
    return loss.sum() / positive.sum().clamp(min=1)
