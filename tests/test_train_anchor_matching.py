"""SSD anchor matching on hand-made boxes."""

import numpy as np
import torch

from models.detector import DetectorNet, encode_boxes
from training.anchors_match import (TOP_K_MIN_IOU, box_iou, covered_anchors, cxcywh_to_xyxy, match_anchors,
                                    match_batch)

ANCHORS = torch.tensor([[0.25, 0.25, 0.2, 0.2],   # 0: top-left
                        [0.30, 0.25, 0.2, 0.2],   # 1: shifted right of 0 (IoU 0.6 with box A)
                        [0.75, 0.75, 0.4, 0.4],   # 2: bottom-right, large
                        [0.75, 0.75, 0.1, 0.1]])  # 3: bottom-right, small


def test_iou_of_hand_made_boxes():
    a = torch.tensor([[0.0, 0.0, 2.0, 2.0]])
    b = torch.tensor([[1.0, 1.0, 3.0, 3.0], [0.0, 0.0, 2.0, 2.0], [5.0, 5.0, 6.0, 6.0]])
    np.testing.assert_allclose(box_iou(a, b).numpy(), [[1 / 7, 1.0, 0.0]], rtol=1e-6)


def test_threshold_positives_and_the_best_anchor_of_every_box():
    box_a = cxcywh_to_xyxy(ANCHORS[0:1])            # identical to anchor 0
    box_b = torch.tensor([[0.70, 0.70, 0.80, 0.80]])  # IoU 1.0 with anchor 3, 1/16 with anchor 2
    positive, matched = match_anchors(torch.cat([box_a, box_b]), ANCHORS, 0.5)
    assert positive.tolist() == [True, True, False, True]
    np.testing.assert_allclose(matched[1].numpy(), box_a[0].numpy())
    np.testing.assert_allclose(matched[3].numpy(), box_b[0].numpy())


def test_a_box_below_the_threshold_still_gets_its_best_anchor():
    box = torch.tensor([[0.60, 0.60, 0.75, 0.75]])  # IoU < 0.5 with every anchor, best is 2
    iou = box_iou(box, cxcywh_to_xyxy(ANCHORS))[0]
    assert float(iou.max()) < 0.5 and int(iou.argmax()) == 2
    positive, matched = match_anchors(box, ANCHORS, 0.5)
    assert positive.tolist() == [False, False, True, False]
    np.testing.assert_allclose(matched[2].numpy(), box[0].numpy())


def test_top_k_adds_a_boxs_next_best_anchors_above_the_floor():
    box = torch.tensor([[0.60, 0.60, 0.75, 0.75]])  # best anchor 2, IoU < 0.5 with every anchor
    iou = box_iou(box, cxcywh_to_xyxy(ANCHORS))[0]
    order = iou.argsort(descending=True).tolist()
    positive, _ = match_anchors(box, ANCHORS, 0.5, top_k=2)
    expected = {order[0]} | ({order[1]} if float(iou[order[1]]) >= TOP_K_MIN_IOU else set())
    assert set(torch.nonzero(positive).flatten().tolist()) == expected
    wide = cxcywh_to_xyxy(torch.tensor([[0.5, 0.5, 0.4, 0.4]]))
    grid = torch.tensor([[0.5 + dx, 0.5, 0.4, 0.4] for dx in (0.0, 0.1, 0.2, 0.3)])
    # IoU with the four anchors: 1, 0.6, 0.33, 0.14: top 3 keeps the first three, not the last.
    positive, matched = match_anchors(wide, grid, 0.7, top_k=3)
    assert positive.tolist() == [True, True, True, False]
    np.testing.assert_allclose(matched[2].numpy(), wide[0].numpy())


def test_an_image_without_hands_has_no_positive():
    positive, matched = match_anchors(torch.zeros(0, 4), ANCHORS)
    assert not positive.any() and matched.shape == (4, 4)


def test_batch_targets_encode_to_zero_for_a_box_equal_to_its_anchor():
    detector = DetectorNet(width=0.25, last_channels=32, extra_channels=[32, 16])
    anchors = detector.anchors
    boxes = [cxcywh_to_xyxy(anchors[100:101]), torch.zeros(0, 4)]
    positive, deltas, ignored = match_batch(boxes, anchors, encode_boxes, 0.5)
    assert positive.shape == (2, len(anchors)) and deltas.shape == (2, len(anchors), 4)
    assert bool(positive[0, 100]) and not positive[1].any()
    np.testing.assert_allclose(deltas[0, 100].numpy(), 0.0, atol=1e-5)
    assert float(deltas[0][~positive[0]].abs().sum()) == 0.0


def test_anchors_inside_an_ignore_region_are_ignored_unless_positive():
    boxes = [torch.tensor([[0.15, 0.15, 0.35, 0.35]])]          # on anchor 0
    ignore = [torch.tensor([[0.5, 0.5, 1.0, 1.0]])]             # covers anchors 2 and 3
    positive, _, ignored = match_batch(boxes, ANCHORS, encode_boxes, 0.5, ignore)
    assert positive[0].tolist() == [True, True, False, False]
    assert ignored[0].tolist() == [False, False, True, True]
    assert not covered_anchors(torch.tensor([[0.7, 0.7, 0.8, 0.8]]), ANCHORS[2:3]).any()  # 1/16 of it
    _, _, none = match_batch(boxes, ANCHORS, encode_boxes, 0.5)
    assert not none.any()
