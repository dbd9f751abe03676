"""Assigning ground-truth hand boxes to detector anchors (SSD matching).

Boxes are (x1, y1, x2, y2) normalised to [0, 1] of the 256x256 detector input; anchors
are (cx, cy, w, h) in the same units, as the detector's ``anchors`` buffer holds them.
"""

from __future__ import annotations

from typing import Callable

import torch


def cxcywh_to_xyxy(boxes: torch.Tensor) -> torch.Tensor:
    """(..., 4) centre/size boxes to (..., 4) corner boxes."""
    cx, cy, w, h = boxes.unbind(-1)
    return torch.stack([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2], dim=-1)


def box_iou(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Intersection over union of every pair: a (G, 4), b (N, 4) corner boxes -> (G, N)."""
    top_left = torch.maximum(a[:, None, :2], b[None, :, :2])
    bottom_right = torch.minimum(a[:, None, 2:], b[None, :, 2:])
    inter = (bottom_right - top_left).clamp(min=0).prod(dim=-1)
    area_a = (a[:, 2:] - a[:, :2]).clamp(min=0).prod(dim=-1)
    area_b = (b[:, 2:] - b[:, :2]).clamp(min=0).prod(dim=-1)
    return inter / (area_a[:, None] + area_b[None, :] - inter).clamp(min=1e-12)


TOP_K_MIN_IOU = 0.3
"""Least IoU of an anchor that match_anchors makes positive for being among a box's top_k."""


def match_anchors(gt_boxes: torch.Tensor, anchors: torch.Tensor, iou_threshold: float = 0.5,
                  top_k: int = 1) -> tuple[torch.Tensor, torch.Tensor]:
    """Match one image's hand boxes to anchors.

    gt_boxes: (G, 4) corner boxes (G may be 0); anchors: (N, 4) centre/size boxes.
    An anchor is positive when its IoU with some box is >= iou_threshold, or when it is
    among a box's top_k anchors by IoU with an IoU of at least TOP_K_MIN_IOU (so that a box
    lying between the anchor centres of a coarse level still gets several positives); in
    addition the anchor with the highest IoU for each box is positive (no box goes unmatched).
    Returns positive (N,) bool and matched (N, 4): the box each anchor is assigned to
    (its highest-IoU box; the forced best anchor is assigned to its own box), zeros
    where G is 0.
    """
    n = anchors.shape[0]
    if gt_boxes.shape[0] == 0:
        return (torch.zeros(n, dtype=torch.bool, device=anchors.device),
                torch.zeros(n, 4, dtype=anchors.dtype, device=anchors.device))
    iou = box_iou(gt_boxes.to(anchors.dtype), cxcywh_to_xyxy(anchors))  # (G, N)
    best_iou, best_gt = iou.max(dim=0)  # per anchor
    positive = best_iou >= iou_threshold
    if top_k > 1:
        top_iou, top_anchor = iou.topk(min(top_k, n), dim=1)  # per box
        positive[top_anchor[top_iou >= min(TOP_K_MIN_IOU, iou_threshold)]] = True
    best_anchor = iou.argmax(dim=1)  # per box
    for g in range(gt_boxes.shape[0]):
        best_gt[best_anchor[g]] = g
    positive[best_anchor] = True
    return positive, gt_boxes.to(anchors.dtype)[best_gt]


IGNORE_COVER = 0.5
"""An anchor at least this much covered by an ignore region (share of its own area) is ignored."""


def covered_anchors(regions: torch.Tensor, anchors: torch.Tensor,
                    min_cover: float = IGNORE_COVER) -> torch.Tensor:
    """(N,) bool: anchors (N, 4 centre/size) of which some region (R, 4 corner boxes)
    covers at least ``min_cover`` of the anchor's area (all False when R is 0)."""
    if regions.shape[0] == 0:
        return torch.zeros(anchors.shape[0], dtype=torch.bool, device=anchors.device)
    corners = cxcywh_to_xyxy(anchors)
    regions = regions.to(anchors.dtype)
    top_left = torch.maximum(regions[:, None, :2], corners[None, :, :2])
    bottom_right = torch.minimum(regions[:, None, 2:], corners[None, :, 2:])
    inter = (bottom_right - top_left).clamp(min=0).prod(dim=-1)
    area = (anchors[:, 2] * anchors[:, 3]).clamp(min=1e-12)
    return (inter / area[None, :] >= min_cover).any(dim=0)


def match_batch(gt_boxes: list[torch.Tensor], anchors: torch.Tensor,
                encode: Callable[[torch.Tensor, torch.Tensor], torch.Tensor],
                iou_threshold: float = 0.5, ignore_regions: list[torch.Tensor] | None = None,
                top_k: int = 1) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Targets of a batch: positive (B, N) bool, target deltas (B, N, 4) float and
    ignored (B, N) bool.

    gt_boxes: B tensors of shape (G_b, 4) corner boxes; encode: boxes (N, 4), anchors
    (N, 4) -> deltas (N, 4), i.e. models.detector.encode_boxes. Deltas of negative
    anchors are zero. ignore_regions: B tensors (R_b, 4) of cut hands; a non-positive
    anchor they cover (covered_anchors) is ignored: neither positive nor negative.
    iou_threshold and top_k: match_anchors's.
    """
    positives, deltas, ignored = [], [], []
    for b, boxes in enumerate(gt_boxes):
        positive, matched = match_anchors(boxes.to(anchors.device), anchors, iou_threshold, top_k)
        target = encode(matched, anchors) if boxes.shape[0] else torch.zeros_like(matched)
        positives.append(positive)
        deltas.append(torch.where(positive[:, None], target, torch.zeros_like(target)))
        regions = ignore_regions[b].to(anchors.device) if ignore_regions is not None else boxes[:0]
        ignored.append(covered_anchors(regions, anchors) & ~positive)
    return torch.stack(positives), torch.stack(deltas), torch.stack(ignored)
