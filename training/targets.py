"""Training targets of the landmark network: one Gaussian heatmap per keypoint.

Keypoints are given in heatmap pixels (crop coordinates mapped by
runtime.crop_framing.crop_to_heatmap), pixel-centre convention: heatmap pixel (row i,
column j) has its centre at (x=j, y=i). The Gaussian is evaluated at pixel centres, so
its continuous peak lies exactly at the keypoint, sub-pixel offsets included.
"""

from __future__ import annotations

import torch


def gaussian_heatmaps(points: torch.Tensor, size: int, sigma: float) -> torch.Tensor:
    """Unnormalised Gaussians (peak value 1) centred on keypoints.

    points: (..., K, 2) float tensor, x, y in heatmap pixels (may lie outside the map,
    giving a faint or all-zero heatmap). Returns (..., K, size, size) float32 on the
    same device: exp(-((x - px)^2 + (y - py)^2) / (2 sigma^2)).
    """
    points = points.to(torch.float32)
    grid = torch.arange(size, dtype=torch.float32, device=points.device)
    dx = grid - points[..., 0:1]  # (..., K, size): x distance of every column
    dy = grid - points[..., 1:2]  # (..., K, size): y distance of every row
    gx = torch.exp(-(dx * dx) / (2.0 * sigma * sigma))
    gy = torch.exp(-(dy * dy) / (2.0 * sigma * sigma))
    return gy.unsqueeze(-1) * gx.unsqueeze(-2)


def keypoint_weights(visible: torch.Tensor, invisible_weight: float = 0.0) -> torch.Tensor:
    """Loss weight of every keypoint: 1 where visible, invisible_weight elsewhere.

    visible: (..., K) bool tensor. Returns (..., K) float32.
    """
    weights = torch.full(visible.shape, float(invisible_weight), dtype=torch.float32,
                         device=visible.device)
    return torch.where(visible, torch.ones_like(weights), weights)
