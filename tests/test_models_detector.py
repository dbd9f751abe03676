"""DetectorNet: shapes, anchors, SSD box encoding and the in-graph decoding."""

import pytest
import torch

from models import DetectorNet, build_model
from models.anchors import MAX_LOG_SCALE
from models.detector import decode_boxes, encode_boxes


@pytest.fixture(scope="module")
def detector():
    torch.manual_seed(0)
    return DetectorNet().eval()


def test_outputs_shapes_and_ranges(detector):
    x = torch.rand(2, 3, 256, 256)
    with torch.no_grad():
        boxes, scores = detector(x)
        deltas, logits = detector.forward_raw(x)
    n = detector.anchors.shape[0]
    assert boxes.shape == (2, n, 4) and scores.shape == (2, n)
    assert deltas.shape == (2, n, 4) and logits.shape == (2, n)
    assert boxes.min() >= 0 and boxes.max() <= 1
    assert (boxes[..., 2:] >= boxes[..., :2]).all()
    assert scores.min() >= 0 and scores.max() <= 1


def test_untrained_scores_start_at_the_prior(detector):
    with torch.no_grad():
        _, scores = detector(torch.rand(1, 3, 256, 256))
    assert abs(scores.mean().item() - 0.01) < 0.005


def test_forward_equals_decode_of_forward_raw(detector):
    x = torch.rand(1, 3, 256, 256)
    with torch.no_grad():
        boxes, scores = detector(x)
        deltas, logits = detector.forward_raw(x)
    torch.testing.assert_close(boxes, decode_boxes(deltas, detector.anchors), rtol=0, atol=1e-7)
    torch.testing.assert_close(scores, torch.sigmoid(logits), rtol=0, atol=1e-7)


def test_anchors_cover_12_px_to_full_input_with_a_stride_8_level(detector):
    anchors = detector.anchors
    assert anchors.shape[1] == 4 and anchors.dtype == torch.float32
    sides = torch.sqrt(anchors[:, 2] * anchors[:, 3]) * 256
    assert sides.min().item() == pytest.approx(12.0, rel=1e-4)
    assert sides.max().item() == pytest.approx(256.0, rel=1e-4)
    # The first level is stride 8: its anchor centres are 8 px apart.
    first_centres = torch.unique(anchors[:, 0][sides < 20] * 256)
    assert first_centres[1] - first_centres[0] == pytest.approx(8.0, abs=1e-3)
    assert first_centres[0] == pytest.approx(4.0, abs=1e-3)


def test_anchor_count_matches_head_layout():
    net = DetectorNet(ratios=(1.0,)).eval()
    per_cell = 2
    assert net.strides == (8, 16, 32, 64, 128, 256)
    cells = sum((256 // s) ** 2 for s in net.strides)
    assert net.anchors.shape[0] == cells * per_cell
    _, logits = net.forward_raw(torch.zeros(1, 3, 256, 256))
    assert logits.shape[1] == net.anchors.shape[0]


def test_encode_decode_round_trip(detector):
    torch.manual_seed(1)
    anchors = detector.anchors
    n = anchors.shape[0]
    centre = torch.rand(n, 2) * 0.6 + 0.2
    size = torch.rand(n, 2) * 0.3 + 0.02
    boxes = torch.cat([centre - size / 2, centre + size / 2], dim=1)
    deltas = encode_boxes(boxes, anchors)
    torch.testing.assert_close(decode_boxes(deltas, anchors), boxes, rtol=0, atol=1e-5)


def test_encoding_of_the_anchor_itself_is_zero(detector):
    a = detector.anchors
    boxes = torch.cat([a[:, :2] - a[:, 2:] / 2, a[:, :2] + a[:, 2:] / 2], dim=1)
    inside = ((boxes >= 0) & (boxes <= 1)).all(dim=1)
    assert inside.sum() > 1000
    deltas = encode_boxes(boxes[inside], a[inside])
    assert deltas.abs().max() < 1e-4


def test_decoding_stays_finite_for_huge_deltas(detector):
    deltas = torch.full((1, detector.anchors.shape[0], 4), 1e4)
    boxes = decode_boxes(deltas, detector.anchors)
    assert torch.isfinite(boxes).all()
    assert MAX_LOG_SCALE > 0


def test_fewer_extra_blocks_give_fewer_levels():
    net = DetectorNet(width=0.25, last_channels=32, extra_channels=[32, 16]).eval()
    assert net.strides == (8, 16, 32, 64, 128)
    boxes, _ = net(torch.zeros(1, 3, 256, 256))
    assert boxes.shape[1] == net.anchors.shape[0] == 4 * sum((256 // s) ** 2 for s in net.strides)


def test_width_multiplier_scales_the_backbone():
    small = sum(p.numel() for p in build_model("detector", width=0.5).parameters())
    large = sum(p.numel() for p in build_model("detector", width=1.0).parameters())
    assert small < large
