"""Heatmap decoding: sub-pixel peaks of synthetic Gaussians, borders, confidence."""

import numpy as np
import pytest

from runtime.heatmaps import decode_heatmaps

SIZE = 64


def gaussian_maps(centres: np.ndarray, sigma: float = 2.0, peak: float = 1.0) -> np.ndarray:
    """(K, 64, 64) float32 Gaussians centred on centres (K, 2) = x, y in heatmap pixels."""
    ys, xs = np.mgrid[0:SIZE, 0:SIZE]
    d2 = (xs[None] - centres[:, 0, None, None]) ** 2 + (ys[None] - centres[:, 1, None, None]) ** 2
    return (peak * np.exp(-d2 / (2 * sigma ** 2))).astype(np.float32)


@pytest.mark.parametrize("blur_sigma", [None, 2.0])
@pytest.mark.parametrize("sigma", [1.5, 2.0, 3.0])
def test_gaussian_peaks_are_found_within_a_tenth_of_a_pixel(blur_sigma, sigma):
    rng = np.random.default_rng(int(sigma * 10))
    centres = rng.uniform(1.0, SIZE - 2.0, size=(21 * 20, 2))
    for chunk in np.split(centres, 20):
        decoded = decode_heatmaps(gaussian_maps(chunk, sigma), blur_sigma)
        assert decoded.shape == (21, 3) and decoded.dtype == np.float32
        assert np.abs(decoded[:, :2] - chunk).max() <= 0.1


def test_refinement_beats_the_integer_argmax():
    centres = np.array([[10.3, 20.7], [33.5, 40.25], [50.9, 5.1]])
    decoded = decode_heatmaps(gaussian_maps(centres))
    assert np.abs(decoded[:, :2] - centres).max() < 0.01
    assert np.abs(np.round(centres) - centres).max() > 0.3


def test_noisy_gaussians_are_decoded_better_with_smoothing():
    rng = np.random.default_rng(3)
    centres = rng.uniform(10, 54, size=(21, 2))
    maps = gaussian_maps(centres) + rng.normal(0, 0.05, (21, SIZE, SIZE)).astype(np.float32)
    raw = np.linalg.norm(decode_heatmaps(maps)[:, :2] - centres, axis=1).mean()
    smoothed = np.linalg.norm(decode_heatmaps(maps, 2.0)[:, :2] - centres, axis=1).mean()
    assert smoothed < raw
    assert smoothed < 0.3


def test_peaks_on_the_border_stay_on_the_border_pixel():
    centres = np.array([[0.0, 30.0], [63.0, 30.0], [30.0, 0.0], [0.0, 63.0]])
    decoded = decode_heatmaps(gaussian_maps(centres), 2.0)
    assert np.allclose(decoded[:, :2], centres, atol=1e-4)


def test_confidence_is_the_clipped_peak_value():
    centres = np.array([[20.0, 20.0], [40.0, 40.0], [30.0, 10.0]])
    maps = gaussian_maps(centres) * np.array([0.8, 1.7, 0.3], dtype=np.float32)[:, None, None]
    assert np.allclose(decode_heatmaps(maps)[:, 2], [0.8, 1.0, 0.3], atol=1e-6)


def test_flat_and_negative_maps_give_finite_points():
    maps = np.stack([np.zeros((SIZE, SIZE)), -np.ones((SIZE, SIZE)),
                     np.random.default_rng(0).normal(size=(SIZE, SIZE))]).astype(np.float32)
    decoded = decode_heatmaps(maps, 2.0)
    assert np.isfinite(decoded).all()
    assert decoded[0, 2] == 0.0 and decoded[1, 2] == 0.0
    assert ((decoded[:, :2] >= -0.5) & (decoded[:, :2] <= SIZE - 0.5)).all()


@pytest.mark.parametrize("blur_sigma", [None, 2.0])
def test_peaks_at_corners_and_near_borders_are_refined_along_the_free_axis(blur_sigma):
    # the first map's peak in the top-left corner and the last map's in the bottom-right one:
    # their 3x3 neighbourhoods reach past both ends of the stacked maps
    centres = np.array([[0.0, 0.0], [0.0, 30.3], [63.0, 40.7], [20.4, 63.0], [3.4, 30.6], [60.2, 4.3], [63.0, 63.0]])
    decoded = decode_heatmaps(gaussian_maps(centres), blur_sigma)
    assert np.abs(decoded[:, :2] - centres).max() <= 0.1
