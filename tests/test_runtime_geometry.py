"""Coordinate round trips: crop -> heatmap -> frame (upright and rotated regions) and letterbox."""

import cv2
import numpy as np
import pytest

from runtime.crop_framing import apply_affine, crop_to_heatmap, frame_to_crop_matrix, region_from_box
from runtime.landmarks import crop_hand, heatmap_points_to_frame
from runtime.letterbox import (Letterboxer, fit_letterbox, frame_to_input, input_to_frame, normalized_boxes_to_frame,
                              shrink)

CROP, HEATMAP = 256, 64


@pytest.mark.parametrize("angle", [0.0, 30.0, -75.0, 180.0])
@pytest.mark.parametrize("box", [(100, 120, 180, 260), (-40, -10, 30, 90), (600, 400, 700, 520)])
def test_frame_points_survive_crop_heatmap_frame(box, angle):
    rng = np.random.default_rng(0)
    region = region_from_box(box, scale=1.5, angle_deg=angle)
    matrix = frame_to_crop_matrix(region, CROP)
    frame_points = np.array([region.cx, region.cy]) + rng.uniform(-0.4, 0.4, (21, 2)) * region.side
    heatmap_points = crop_to_heatmap(apply_affine(matrix, frame_points), CROP, HEATMAP)
    back = heatmap_points_to_frame(heatmap_points, matrix, CROP, HEATMAP)
    assert np.allclose(back, frame_points, atol=1e-9)


@pytest.mark.parametrize("angle", [0.0, 40.0])
def test_a_bright_pixel_lands_where_the_matrix_says(angle):
    frame = np.zeros((480, 640, 3), np.uint8)
    frame[200, 300] = 255
    box = (250, 150, 350, 260)
    crop, matrix = crop_hand(frame, box, CROP, 1.5, angle)
    u, v = apply_affine(matrix, np.array([300.0, 200.0]))
    peak = np.unravel_index(np.argmax(crop[..., 0].astype(float)), crop.shape[:2])
    assert abs(peak[1] - u) <= 1.0 and abs(peak[0] - v) <= 1.0
    assert crop.shape == (CROP, CROP, 3) and crop.dtype == np.uint8


@pytest.mark.parametrize("size", [(640, 480), (480, 640), (1, 1), (1000, 7), (4000, 3000), (256, 256)])
def test_letterbox_round_trip(size):
    width, height = size
    lb = fit_letterbox(width, height, 256, 256)
    assert 1 <= lb.new_w <= 256 and 1 <= lb.new_h <= 256
    assert max(lb.new_w, lb.new_h) == 256
    points = np.random.default_rng(1).uniform([-0.5, -0.5], [width - 0.5, height - 0.5], (50, 2))
    assert np.allclose(input_to_frame(frame_to_input(points, lb), lb), points, atol=1e-9)
    corners = frame_to_input(np.array([[-0.5, -0.5], [width - 0.5, height - 0.5]]), lb)
    assert np.allclose(corners, [[lb.pad_x - 0.5, lb.pad_y - 0.5],
                                 [lb.pad_x + lb.new_w - 0.5, lb.pad_y + lb.new_h - 0.5]])


def test_letterbox_image_is_centred_and_padded():
    frame = np.full((480, 640, 3), 200, np.uint8)
    canvas, lb = Letterboxer(256, 256, pad_value=0)(frame)
    assert (lb.new_w, lb.new_h, lb.pad_x, lb.pad_y) == (256, 192, 0, 32)
    assert canvas.shape == (256, 256, 3)
    assert (canvas[:32] == 0).all() and (canvas[-32:] == 0).all()
    assert (canvas[32:224] == 200).all()


def test_letterbox_places_content_where_the_mapping_says():
    frame = np.zeros((300, 900, 3), np.uint8)
    cv2.rectangle(frame, (450, 100), (539, 189), (255, 255, 255), -1)
    canvas, lb = Letterboxer(256, 256)(frame)
    ys, xs = np.nonzero(canvas[..., 0] > 127)
    expected = frame_to_input(np.array([[449.5, 99.5], [539.5, 189.5]]), lb)
    assert abs(xs.min() - 0.5 - expected[0, 0]) <= 1 and abs(xs.max() + 0.5 - expected[1, 0]) <= 1
    assert abs(ys.min() - 0.5 - expected[0, 1]) <= 1 and abs(ys.max() + 0.5 - expected[1, 1]) <= 1


def blob_frame(width, height, centre, sigma):
    """A width x height BGR frame with one Gaussian blob (sigma pixels) at centre (x, y)."""
    ys, xs = np.mgrid[0:height, 0:width]
    blob = 255 * np.exp(-((xs - centre[0]) ** 2 + (ys - centre[1]) ** 2) / (2 * sigma ** 2))
    return np.repeat(blob[..., None], 3, axis=2).round().astype(np.uint8)


def centroid(image):
    """Intensity-weighted centre (x, y) of an image's first channel."""
    weights = image[..., 0].astype(np.float64)
    ys, xs = np.mgrid[0:image.shape[0], 0:image.shape[1]]
    return np.array([(xs * weights).sum(), (ys * weights).sum()]) / weights.sum()


@pytest.mark.parametrize("size", [(1920, 1080), (1280, 720), (3840, 2160), (1919, 1079), (640, 480)])
def test_shrink_keeps_the_one_resize_geometry_and_matches_inter_area(size):
    width, height = size
    lb = fit_letterbox(width, height, 256, 256)
    frame = blob_frame(width, height, (0.61 * width, 0.37 * height), sigma=width / 60)
    small = shrink(frame, lb.new_w, lb.new_h)
    assert small.shape == (lb.new_h, lb.new_w, 3) and small.dtype == np.uint8
    expected = frame_to_input(np.array([0.61 * width, 0.37 * height]), lb) - [lb.pad_x, lb.pad_y]
    assert np.abs(centroid(small) - expected).max() < 0.05
    area = cv2.resize(frame, (lb.new_w, lb.new_h), interpolation=cv2.INTER_AREA)
    assert np.abs(small.astype(int) - area.astype(int)).max() <= 3


def test_shrink_returns_a_frame_of_the_target_size_unchanged_and_enlarges_small_ones():
    frame = blob_frame(256, 144, (100, 70), sigma=5)
    assert shrink(frame, 256, 144) is frame
    assert shrink(frame[:72, :128], 256, 144).shape == (144, 256, 3)


def test_normalised_boxes_map_back_to_frame_boxes():
    lb = fit_letterbox(640, 480, 256, 256)
    frame_box = np.array([[100.0, 50.0, 300.0, 400.0]])
    corners = frame_to_input(frame_box.reshape(2, 2), lb)
    normalised = ((corners + 0.5) / 256).reshape(1, 4)
    assert np.allclose(normalized_boxes_to_frame(normalised, lb), frame_box, atol=1e-3)
    swapped = normalised[:, [2, 3, 0, 1]]
    assert np.allclose(normalized_boxes_to_frame(swapped, lb), frame_box, atol=1e-3)
    outside = np.array([[-0.2, -0.2, 1.3, 1.3]])
    assert np.allclose(normalized_boxes_to_frame(outside, lb), [[-0.5, -0.5, 639.5, 479.5]])


def test_invert_affine_is_the_matrix_inverse_and_refuses_singular_matrices():
    from runtime.crop_framing import invert_affine

    matrix = np.array([[0.8, -0.3, 12.0], [0.25, 1.1, -7.0]])
    full = np.vstack([matrix, [0.0, 0.0, 1.0]])
    assert np.allclose(invert_affine(matrix), np.linalg.inv(full)[:2])
    with pytest.raises(np.linalg.LinAlgError):
        invert_affine(np.array([[1.0, 2.0, 0.0], [2.0, 4.0, 1.0]]))
