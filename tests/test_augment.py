"""Augmentation keeps labels on the image content they label."""

import cv2
import numpy as np
import pytest

from runtime.landmarks import crop_hand
from runtime.letterbox import Letterboxer, normalized_boxes_to_frame
from training.augment import (DetectorExample, camera_effects, color_jitter, detector_example,
                              landmark_example, mosaic_example, quarter_turn_matrix, split_boxes,
                              transform_boxes, warp_antialiased)
from training.train_config import CropAugment, FrameAugment
from training.synth.degrade import low_light
from training.sample import HandAnnotation, Sample

STRONG_CROP = CropAugment(scale=0.3, rotation=180.0, shift=0.15, flip=0.5, color=0.3, blur=0.0)


def dot_image(width, height, point, radius=3):
    """Black BGR image with a white Gaussian blob centred exactly on a sub-pixel point."""
    ys, xs = np.mgrid[0:height, 0:width]
    blob = np.exp(-((xs - point[0]) ** 2 + (ys - point[1]) ** 2) / (2 * radius ** 2))
    return np.repeat((blob * 255).astype(np.uint8)[..., None], 3, axis=2)


def centroid(gray):
    """Intensity-weighted centre (x, y) of an image's bright part (pixel-centre convention)."""
    weights = np.where(gray > gray.max() * 0.3, gray.astype(np.float64), 0.0)
    ys, xs = np.mgrid[0:gray.shape[0], 0:gray.shape[1]]
    return np.array([(xs * weights).sum(), (ys * weights).sum()]) / weights.sum()


def hand_around(point, side=60.0, handedness="left"):
    keypoints = np.tile(np.asarray(point, np.float32), (21, 1))
    keypoints[1:] += np.random.default_rng(0).uniform(-side / 2, side / 2, (20, 2)).astype(np.float32)
    box = [point[0] - side / 2, point[1] - side / 2, point[0] + side / 2, point[1] + side / 2]
    return HandAnnotation(keypoints, np.ones(21, bool), box, handedness)


@pytest.mark.parametrize("seed", range(6))
def test_landmark_crop_moves_the_dot_with_its_keypoint(seed):
    point = (143.3, 97.6)
    image = dot_image(320, 240, point)
    hand = hand_around(point)
    example = landmark_example(image, hand, np.random.default_rng(seed), STRONG_CROP)
    assert example.image.shape == (256, 256, 3) and example.image.dtype == np.uint8
    found = centroid(example.image[..., 0].astype(np.float64))
    # keypoint 0 sits on the dot; crop side is ~60 * 1.5 px -> ~2.8 crop px per frame px
    np.testing.assert_allclose(found, example.keypoints[0], atol=1.0)


def test_quarter_turned_crops_keep_the_dot_on_its_keypoint_and_turn_by_every_quarter():
    hand = hand_around((150.0, 110.0))
    image = dot_image(320, 240, hand.keypoints[5])
    plain = landmark_example(image, hand, None)
    turning = CropAugment(scale=0.0, rotation=0.0, shift=0.0, flip=0.0, color=0.0, blur=0.0, quarter_turn=1.0)
    turns = set()
    for seed in range(12):
        example = landmark_example(image, hand, np.random.default_rng(seed), turning)
        np.testing.assert_allclose(centroid(example.image[..., 0].astype(np.float64)), example.keypoints[5], atol=1.0)
        before, after = plain.keypoints[5] - 127.5, example.keypoints[5] - 127.5
        turn = np.degrees(np.arctan2(after[1], after[0]) - np.arctan2(before[1], before[0])) % 360.0
        assert min(abs(turn - q) for q in (90.0, 180.0, 270.0)) < 1.0
        turns.add(int(round(turn / 90.0)))
    assert turns == {1, 2, 3}


def test_flip_swaps_handedness_and_mirrors_keypoints():
    point = (120.0, 100.0)
    image = dot_image(240, 200, point)
    hand = hand_around(point, handedness="left")
    plain = landmark_example(image, hand, np.random.default_rng(1), CropAugment(scale=0, rotation=0, shift=0, flip=0.0, color=0, blur=0))
    flipped = landmark_example(image, hand, np.random.default_rng(1), CropAugment(scale=0, rotation=0, shift=0, flip=1.0, color=0, blur=0))
    assert plain.handedness == "left" and flipped.handedness == "right"
    np.testing.assert_allclose(flipped.keypoints[:, 0], 255.0 - plain.keypoints[:, 0], atol=1e-4)
    np.testing.assert_allclose(flipped.keypoints[:, 1], plain.keypoints[:, 1], atol=1e-4)
    np.testing.assert_array_equal(flipped.image, plain.image[:, ::-1])


def test_unaugmented_crop_is_the_runtimes_crop_in_rgb():
    rng = np.random.default_rng(3)
    image = rng.integers(0, 255, (180, 260, 3), dtype=np.uint8)
    hand = hand_around((130.0, 90.0), side=70.0)
    example = landmark_example(image, hand, None)
    runtime_crop, matrix = crop_hand(image, hand.box, 256, 1.5)
    np.testing.assert_array_equal(example.image, runtime_crop[..., ::-1])
    np.testing.assert_allclose(example.matrix, matrix)


@pytest.mark.parametrize("quarter_turn", [0.0, 1.0])
@pytest.mark.parametrize("seed", range(6))
def test_detector_box_stays_on_the_hand_it_labels(seed, quarter_turn):
    image = np.zeros((300, 480, 3), np.uint8)
    box = np.array([200.0, 110.0, 259.0, 189.0])  # pixel centres of the filled rectangle's corners
    image[110:190, 200:260] = 255
    hand = HandAnnotation(np.tile(box[:2], (21, 1)), np.ones(21, bool), box)
    aug = FrameAugment(crop_min=0.4, crop_max=1.3, plain_prob=0.2, min_visible=0.99, flip=0.5,
                       color=0.0, blur=0.0, quarter_turn=quarter_turn)
    example = detector_example(Sample(image, [hand]), np.random.default_rng(seed), aug)
    assert example.image.shape == (256, 256, 3)
    bright = np.argwhere(example.image[..., 0] > 127)
    if len(example.boxes) == 0:  # the window cut the hand: nothing bright may be fully inside
        return
    (x1, y1, x2, y2), = example.boxes * 256  # input edges
    # outer edges of the bright region vs. the box: the box spans the rectangle's pixel
    # centres, so each side is within about half a scaled pixel + interpolation.
    assert abs(bright[:, 1].min() - x1) < 1.5 and abs(bright[:, 1].max() + 1 - x2) < 1.5
    assert abs(bright[:, 0].min() - y1) < 1.5 and abs(bright[:, 0].max() + 1 - y2) < 1.5


@pytest.mark.parametrize("turns", [1, 2, 3, 4])
def test_quarter_turn_matrix_moves_points_as_rot90_moves_pixels(turns):
    image = np.zeros((8, 8), np.uint8)
    image[1, 6] = 255  # x 6, y 1
    turned = np.rot90(image, turns)
    y, x = np.argwhere(turned == 255)[0]
    np.testing.assert_allclose(quarter_turn_matrix(8, turns) @ [6.0, 1.0, 1.0], [x, y])


def test_turned_inputs_are_drawn_only_when_asked_and_every_turn_occurs():
    image = np.zeros((256, 256, 3), np.uint8)
    image[20:60, 150:230] = 255  # a wide bright bar in the top right
    hand = HandAnnotation(np.tile([150.0, 20.0], (21, 1)), np.ones(21, bool), np.array([150.0, 20.0, 229.0, 59.0]))
    plain = FrameAugment(plain_prob=1.0, flip=0.0, color=0.0, blur=0.0)
    kept = detector_example(Sample(image, [hand]), np.random.default_rng(0), plain)
    np.testing.assert_array_equal(kept.image[..., 0], image[..., 0])
    turning = FrameAugment(plain_prob=1.0, flip=0.0, color=0.0, blur=0.0, quarter_turn=1.0)
    seen = set()
    for seed in range(12):
        example = detector_example(Sample(image, [hand]), np.random.default_rng(seed), turning)
        turns = next(k for k in (1, 2, 3) if np.array_equal(example.image[..., 0], np.rot90(image[..., 0], k)))
        seen.add(turns)
        (x1, y1, x2, y2), = example.boxes
        assert (x2 - x1 > y2 - y1) == (turns == 2)  # a quarter turn stands the wide bar up
    assert seen == {1, 2, 3}


def test_unaugmented_detector_input_is_the_runtimes_letterbox():
    rng = np.random.default_rng(4)
    image = rng.integers(0, 255, (200, 370, 3), dtype=np.uint8)
    box = np.array([30.0, 40.0, 150.0, 170.0], np.float32)
    hand = HandAnnotation(np.tile(box[:2], (21, 1)), np.ones(21, bool), box)
    example = detector_example(Sample(image, [hand]), None)
    canvas, letterbox = Letterboxer(256, 256, 0)(image)
    np.testing.assert_array_equal(example.image, canvas[..., ::-1])
    np.testing.assert_allclose(normalized_boxes_to_frame(example.boxes, letterbox)[0], box, atol=1e-3)


def test_boxes_cut_by_the_input_edge_are_clipped_or_dropped():
    shift = np.array([[1.0, 0.0, -50.0], [0.0, 1.0, 0.0]])  # frame x - 50 = input x
    boxes = np.array([[60.0, 10.0, 89.5, 40.0],     # inside: kept as is
                      [30.0, 10.0, 89.5, 40.0],     # 1/3 cut off on the left
                      [140.0, 10.0, 200.0, 40.0]])  # right of the input
    kept = transform_boxes(boxes, shift, 100, min_visible=0.5)
    np.testing.assert_allclose(kept * 100, [[10.5, 10.5, 40.0, 40.5], [0.0, 10.5, 40.0, 40.5]])
    assert len(transform_boxes(boxes, shift, 100, min_visible=0.7)) == 1


def test_antialiased_warp_keeps_geometry_when_shrinking_a_lot():
    point = (611.4, 402.8)
    image = dot_image(1280, 720, point, radius=12)
    matrix = np.array([[0.2, 0.0, 3.0], [0.0, 0.2, 50.0]])
    out = warp_antialiased(image, matrix, 256)
    expected = matrix[:, :2] @ np.array(point) + matrix[:, 2]
    np.testing.assert_allclose(centroid(out[..., 0].astype(np.float64)), expected, atol=0.3)
    plain = cv2.warpAffine(image, matrix, (256, 256), flags=cv2.INTER_LINEAR)
    assert np.abs(out.astype(int) - plain.astype(int)).mean() < 2.0


def test_color_jitter_keeps_shape_and_strength_zero_is_identity():
    image = np.random.default_rng(0).integers(0, 255, (32, 32, 3), dtype=np.uint8)
    rng = np.random.default_rng(1)
    assert color_jitter(image, rng, 0.0) is image
    jittered = color_jitter(image, rng, 0.5)
    assert jittered.shape == image.shape and jittered.dtype == np.uint8
    assert not np.array_equal(jittered, image)


def test_color_jitter_is_brightness_then_contrast_then_saturation_within_one_grey_level():
    image = np.random.default_rng(2).integers(0, 256, (24, 40, 3), dtype=np.uint8)
    b, c, s = 1.0 + np.random.default_rng(3).uniform(-0.4, 0.4, size=3)
    out = image.astype(np.float64) * b
    out = (out - out.mean()) * c + out.mean()
    grey = out.mean(axis=2, keepdims=True)
    expected = np.clip(grey + (out - grey) * s, 0, 255)
    got = color_jitter(image, np.random.default_rng(3), 0.4)
    assert np.abs(got.astype(np.float64) - expected).max() < 1.0


def test_cut_boxes_become_ignore_regions_not_background():
    shift = np.array([[1.0, 0.0, -50.0], [0.0, 1.0, 0.0]])  # frame x - 50 = input x
    boxes = np.array([[60.0, 10.0, 89.5, 40.0],     # inside
                      [20.0, 10.0, 79.5, 40.0],     # half cut off on the left
                      [160.0, 10.0, 220.0, 40.0]])  # right of the input: gone
    kept, cut = split_boxes(boxes, shift, 100, min_visible=0.7)
    np.testing.assert_allclose(kept * 100, [[10.5, 10.5, 40.0, 40.5]])
    np.testing.assert_allclose(cut * 100, [[0.0, 10.5, 30.0, 40.5]])


@pytest.mark.parametrize("seed", range(8))
def test_close_up_window_makes_the_hand_fill_most_of_the_input(seed):
    image = np.zeros((480, 640, 3), np.uint8)
    hand = hand_around((400.0, 200.0), side=50.0)
    aug = FrameAugment(plain_prob=0.0, zoom_prob=1.0, zoom_fill_min=0.6, zoom_fill_max=1.0, flip=0.0, color=0.0,
                       blur=0.0, min_visible=0.4)
    example = detector_example(Sample(image, [hand]), np.random.default_rng(seed), aug)
    regions = np.concatenate([example.boxes, example.ignore])
    assert len(regions) == 1
    width, height = regions[0, 2:] - regions[0, :2]
    if len(example.boxes):  # whole enough: the hand's side is 60-100% of the input's
        assert 0.5 <= max(width, height) <= 1.0


def test_mosaic_tiles_images_and_moves_boxes_into_their_quarter():
    tiles = []
    for k in range(4):
        image = np.full((256, 256, 3), 40 * (k + 1), np.uint8)
        boxes = np.array([[0.25, 0.25, 0.75, 0.75]], np.float32)
        ignore = np.array([[0.0, 0.0, 0.1, 0.1]], np.float32) if k == 3 else np.zeros((0, 4), np.float32)
        tiles.append(DetectorExample(image, boxes, ignore))
    mosaic = mosaic_example(tiles)
    assert mosaic.image.shape == (256, 256, 3)
    assert mosaic.image[10, 10, 0] == 40 and mosaic.image[10, 200, 0] == 80
    assert mosaic.image[200, 10, 0] == 120 and mosaic.image[200, 200, 0] == 160
    np.testing.assert_allclose(mosaic.boxes, [[0.125, 0.125, 0.375, 0.375], [0.625, 0.125, 0.875, 0.375],
                                              [0.125, 0.625, 0.375, 0.875], [0.625, 0.625, 0.875, 0.875]])
    np.testing.assert_allclose(mosaic.ignore, [[0.5, 0.5, 0.55, 0.55]])
    with pytest.raises(ValueError, match="4 tiles"):
        mosaic_example(tiles[:3])


def test_camera_effects_keep_shape_and_darken_in_low_light():
    image = np.full((64, 64, 3), 200, np.uint8)
    out = camera_effects(image, np.random.default_rng(0), 1.0)
    assert out.shape == image.shape and out.dtype == np.uint8
    assert camera_effects(image, np.random.default_rng(0), 0.0) is image
    dim = low_light(image, np.random.default_rng(1))
    assert dim.shape == image.shape and dim.mean() < 0.6 * image.mean()


@pytest.mark.parametrize("turn", [0.0, 70.0, 180.0, -110.0])
def test_upright_crops_stand_the_hand_up_whatever_its_turn(turn):
    from tests.test_turned_crops import posed
    from training.augment import landmark_example

    points = posed(turn, centre=(160.0, 120.0))
    hand = HandAnnotation(keypoints=points[:, :2].astype(np.float32), visible=np.ones(21, bool),
                          box=np.array([*points[:, :2].min(axis=0), *points[:, :2].max(axis=0)], np.float32))
    still = CropAugment(scale=0.0, rotation=0.0, shift=0.0, flip=0.0, color=0.0, blur=0.0, upright=1.0)
    example = landmark_example(np.zeros((240, 320, 3), np.uint8), hand, np.random.default_rng(0), still)
    wrist, middle = example.keypoints[0], example.keypoints[9]
    assert middle[1] < wrist[1] and abs(middle[0] - wrist[0]) < 0.2 * (wrist[1] - middle[1])
    plain = landmark_example(np.zeros((240, 320, 3), np.uint8), hand, np.random.default_rng(0),
                             CropAugment(scale=0.0, rotation=0.0, shift=0.0, flip=0.0, color=0.0, blur=0.0))
    if turn == 180.0:
        assert plain.keypoints[9, 1] > plain.keypoints[0, 1]  # without it the hand stays upside down
