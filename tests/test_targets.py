"""Heatmap targets: Gaussian peaks at the keypoint's sub-pixel spot, visibility weights."""

import numpy as np
import torch

from runtime.crop_framing import crop_to_heatmap, heatmap_to_crop
from runtime.heatmaps import decode_heatmaps
from training.targets import gaussian_heatmaps, keypoint_weights


def test_peak_is_at_the_nearest_pixel_and_the_runtime_decoder_recovers_the_subpixel_spot():
    points = torch.tensor([[20.3, 31.7], [5.0, 5.0], [40.75, 12.2]])
    maps = gaussian_heatmaps(points, 64, sigma=2.0)
    assert maps.shape == (3, 64, 64) and maps.dtype == torch.float32
    flat = maps.reshape(3, -1).argmax(dim=1)
    assert torch.equal(torch.stack([flat % 64, flat // 64], dim=1), points.round().long())
    decoded = decode_heatmaps(maps.numpy())
    np.testing.assert_allclose(decoded[:, :2], points.numpy(), atol=1e-3)
    assert maps[1, 5, 5] == 1.0  # an on-pixel keypoint peaks at exactly 1


def test_crop_keypoints_round_trip_through_targets_and_the_runtime_decoder():
    crop_points = np.array([[100.0, 37.5], [12.25, 200.8], [255.0, 0.0], [128.0, 128.0]])
    heatmap_points = crop_to_heatmap(crop_points, 256, 64)
    maps = gaussian_heatmaps(torch.from_numpy(heatmap_points).float(), 64, sigma=2.0)
    decoded = heatmap_to_crop(decode_heatmaps(maps.numpy())[:, :2], 256, 64)
    inside = (heatmap_points > 0.5).all(axis=1) & (heatmap_points < 62.5).all(axis=1)
    np.testing.assert_allclose(decoded[inside], crop_points[inside], atol=0.01)


def test_sigma_sets_the_width_and_batches_broadcast():
    points = torch.tensor([[[10.0, 10.0]], [[30.0, 40.0]]])  # (B=2, K=1, 2)
    narrow = gaussian_heatmaps(points, 64, sigma=1.0)
    wide = gaussian_heatmaps(points, 64, sigma=3.0)
    assert narrow.shape == (2, 1, 64, 64)
    np.testing.assert_allclose(float(narrow[0, 0, 10, 12]), np.exp(-4 / 2), rtol=1e-6)
    np.testing.assert_allclose(float(wide[1, 0, 40, 33]), np.exp(-9 / 18), rtol=1e-6)


def test_keypoint_far_outside_the_map_gives_an_empty_heatmap():
    maps = gaussian_heatmaps(torch.tensor([[-40.0, 10.0]]), 64, sigma=2.0)
    assert float(maps.max()) < 1e-20


def test_visible_keypoints_weigh_one_and_the_rest_the_invisible_weight():
    visible = torch.tensor([[True, False, True], [False, False, True]])
    np.testing.assert_array_equal(keypoint_weights(visible).numpy(), visible.float().numpy())
    np.testing.assert_allclose(keypoint_weights(visible, 0.25).numpy(),
                               [[1.0, 0.25, 1.0], [0.25, 0.25, 1.0]])
