"""Peer backend (MediaPipe's pipeline, every model set): anchors, letterbox, palm decoding,
weighted NMS, rotated regions, region association, landmark mapping, handedness. Pure
functions: no model files needed."""

import math

import numpy as np
import pytest

from runtime.errors import ModelFileError
from runtime.peer.anchors import palm_anchors
from runtime.peer.model_sets import peer_model_paths
from runtime.peer.landmarks import handedness_of, landmarks_to_frame
from runtime.peer.palm import Palm, decode_palms, letterbox_matrix, palms_to_frame, weighted_nms
from runtime.peer.roi import (HandRegion, associate, region_from_landmarks, region_from_palm,
                              region_iou)
from runtime.tracking import Track
from runtime.crop_framing import apply_affine, hand_rotation, invert_affine


def test_anchor_count_and_layout():
    anchors = palm_anchors()
    assert anchors.shape == (2016, 2)
    # stride 8: 24x24 cells, 2 anchors each, row-major; first cell centre (0.5/24, 0.5/24)
    np.testing.assert_allclose(anchors[0], [0.5 / 24, 0.5 / 24], atol=1e-7)
    np.testing.assert_allclose(anchors[1], anchors[0])
    np.testing.assert_allclose(anchors[2], [1.5 / 24, 0.5 / 24], atol=1e-7)
    np.testing.assert_allclose(anchors[2 * 24], [0.5 / 24, 1.5 / 24], atol=1e-7)
    # stride 16: three layers merged into one 12x12 grid with 6 anchors per cell
    tail = anchors[1152:]
    assert len(tail) == 864
    np.testing.assert_allclose(tail[:6], np.tile([0.5 / 12, 0.5 / 12], (6, 1)), atol=1e-7)
    np.testing.assert_allclose(tail[6], [1.5 / 12, 0.5 / 12], atol=1e-7)
    np.testing.assert_allclose(tail[-1], [11.5 / 12, 11.5 / 12], atol=1e-7)


def test_decode_round_trip_on_hand_made_regressors():
    anchors = palm_anchors()
    raw = np.zeros((2016, 18), np.float32)
    logits = np.full(2016, -20.0, np.float32)
    i = 700
    box = np.array([0.30, 0.40, 0.50, 0.70])        # x1 y1 x2 y2, normalised
    keypoints = np.array([[0.35 + 0.02 * k, 0.65 - 0.03 * k] for k in range(7)])
    centre = (box[:2] + box[2:]) / 2
    raw[i, 0:2] = (centre - anchors[i]) * 192
    raw[i, 2:4] = (box[2:] - box[:2]) * 192
    raw[i, 4:] = ((keypoints - anchors[i]) * 192).ravel()
    logits[i] = 2.0
    boxes, points, scores = decode_palms(raw, logits, anchors)
    np.testing.assert_allclose(boxes[i], box, atol=1e-5)
    np.testing.assert_allclose(points[i], keypoints, atol=1e-5)
    assert scores[i] == pytest.approx(1 / (1 + math.exp(-2.0)))
    assert scores[0] < 1e-8


def test_weighted_nms_averages_clusters_by_score():
    boxes = np.array([[0, 0, 10, 10], [1, 0, 11, 10], [50, 50, 60, 60]], np.float32)
    keypoints = np.stack([np.full((7, 2), v, np.float32) for v in (0.0, 3.0, 55.0)])
    scores = np.array([0.9, 0.3, 0.6], np.float32)
    palms = weighted_nms(boxes, keypoints, scores, iou_threshold=0.3)
    assert len(palms) == 2
    assert palms[0].score == pytest.approx(0.9)
    np.testing.assert_allclose(palms[0].box, [0.25, 0, 10.25, 10], atol=1e-5)   # (0*0.9 + 1*0.3) / 1.2
    np.testing.assert_allclose(palms[0].keypoints, 0.75, atol=1e-5)
    np.testing.assert_allclose(palms[1].box, boxes[2])
    assert len(weighted_nms(boxes, keypoints, scores, 0.3, max_keep=1)) == 1


@pytest.mark.parametrize("direction, expected", [((0, -1), 0.0), ((1, 0), math.pi / 2), ((-1, 0), -math.pi / 2),
                                                 ((1, -1), math.pi / 4)])
def test_hand_rotation(direction, expected):
    wrist = np.array([100.0, 100.0])
    assert hand_rotation(wrist, wrist + 30 * np.array(direction)) == pytest.approx(expected)


@pytest.mark.parametrize("rotation", [0.0, 0.7, -2.0, math.pi / 2])
def test_region_crop_round_trip_puts_fingers_up(rotation):
    region = HandRegion(320.0, 240.0, 200.0, rotation)
    matrix = region.crop_matrix(224)
    # MediaPipe's crop: the region centre lands on 224 / 2 and its side spans the crop
    np.testing.assert_allclose(apply_affine(matrix, [[320.0, 240.0]])[0], [112.0, 112.0], atol=1e-9)
    assert np.hypot(*matrix[0, :2]) == pytest.approx(224 / 200.0)
    crop_pts = np.array([[10.0, 20.0], [200.0, 150.0]])
    back = apply_affine(matrix, apply_affine(invert_affine(matrix), crop_pts))
    np.testing.assert_allclose(back, crop_pts, atol=1e-9)
    # a point above the crop centre is, in the frame, in the direction with this rotation
    up = apply_affine(invert_affine(matrix), [[112.0, 0.0]])[0] - [320.0, 240.0]
    assert hand_rotation([0.0, 0.0], up) == pytest.approx(rotation, abs=1e-9)


def test_region_from_palm_shifts_towards_fingers():
    box = np.array([100, 100, 140, 140], np.float32)
    keypoints = np.zeros((7, 2), np.float32)
    keypoints[0], keypoints[2] = (110, 120), (130, 120)            # hand pointing right
    region = region_from_palm(box, keypoints)
    assert region.rotation == pytest.approx(math.pi / 2)
    assert region.side == pytest.approx(40 * 2.6)
    assert (region.cx, region.cy) == pytest.approx((140.0, 120.0))  # half a box to the right


def test_landmarks_map_back_and_give_the_next_region():
    region = HandRegion(300.0, 200.0, 180.0, 0.4)
    matrix = region.crop_matrix(224)
    rng = np.random.default_rng(0)
    frame_pts = np.array([300.0, 200.0]) + rng.uniform(-60, 60, (21, 2))
    crop_pts = apply_affine(matrix, frame_pts)
    values = np.concatenate([crop_pts, np.zeros((21, 1))], axis=1).ravel()
    landmarks = landmarks_to_frame(values, 0.9, matrix)
    assert landmarks.shape == (21, 3) and landmarks.dtype == np.float32
    np.testing.assert_allclose(landmarks[:, :2], frame_pts, atol=1e-3)
    np.testing.assert_allclose(landmarks[:, 2], 0.9)
    upright = np.array([[0, 100], [-20, 60], [-30, 40], [-35, 20], [-40, 0], [-15, 30], [-15, 0], [-15, -15],
                        [-15, -30], [0, 30], [0, -5], [0, -20], [0, -35], [15, 30], [15, 0], [15, -15],
                        [15, -30], [30, 35], [30, 10], [30, 0], [30, -10]], np.float64)
    rotated = upright @ np.array([[0.0, -1.0], [1.0, 0.0]]).T + [200.0, 200.0]   # turned to point right
    next_region = region_from_landmarks(rotated)
    assert next_region.rotation == pytest.approx(math.pi / 2, abs=1e-6)
    assert next_region.side == pytest.approx(2.0 * 105.0)      # palm landmarks span 65 x 105 upright


def test_missing_peer_models_name_the_fetch_command(tmp_path):
    with pytest.raises(ModelFileError, match="tools.fetch_peer_models"):
        peer_model_paths(tmp_path)


def test_letterbox_is_mediapipes_centred_square():
    matrix = letterbox_matrix(640, 480)                    # square of side 640, 80 px of zeros above and below
    np.testing.assert_allclose(apply_affine(matrix, [[0.0, -80.0], [640.0, 560.0]]), [[0, 0], [192, 192]])
    palm = Palm(np.array([0.25, 0.25, 0.75, 0.5], np.float32), np.full((7, 2), 0.5, np.float32), 0.9)
    (back,) = palms_to_frame([palm], matrix)
    np.testing.assert_allclose(back.box, [160.0, 80.0, 480.0, 240.0], atol=1e-4)
    np.testing.assert_allclose(back.keypoints, np.full((7, 2), [320.0, 240.0]), atol=1e-4)


def test_region_iou_ignores_rotation():
    a = HandRegion(100.0, 100.0, 40.0, 0.0)
    assert region_iou(a, HandRegion(100.0, 100.0, 40.0, 1.2)) == pytest.approx(1.0)
    assert region_iou(a, HandRegion(120.0, 100.0, 40.0, 0.0)) == pytest.approx(20 * 40 / (2 * 1600 - 800))
    assert region_iou(a, HandRegion(300.0, 100.0, 40.0, 0.0)) == 0.0


def test_association_keeps_the_later_region_and_the_tracked_id():
    palm_a, palm_b = HandRegion(100, 100, 50, 0.0), HandRegion(104, 100, 50, 0.3)   # one hand found twice
    far = HandRegion(400, 100, 50, 0.0)
    tracked = HandRegion(402, 101, 50, 0.1)                                        # a followed hand
    kept = associate([Track(None, palm_a, 1.0), Track(None, palm_b, 1.0), Track(None, far, 1.0), Track(7, tracked, 1.0)])
    assert [(t.track_id, t.region) for t in kept] == [(None, palm_b), (7, tracked)]
    moved = associate([Track(3, palm_a, 1.0), Track(None, palm_b, 1.0)])                     # an id passes to its successor
    assert [(t.track_id, t.region) for t in moved] == [(3, palm_b)]


@pytest.mark.parametrize("score, label, confidence", [(0.97, "Right", 0.97), (0.2, "Left", 0.8), (0.5, "Right", 0.5)])
def test_handedness_is_the_persons_hand_in_the_unmirrored_image(score, label, confidence):
    handedness = handedness_of(score)
    assert handedness.label == label and handedness.score == pytest.approx(confidence)
