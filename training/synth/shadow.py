"""The soft shadow a hand casts on the background behind it."""

from __future__ import annotations

import cv2
import numpy as np

from training.synth.appearance import Light
from training.synth.synth_config import SynthConfig


def sample_shadow(rng: np.random.Generator, config: SynthConfig) -> float:
    """Shadow strength for render_scene: 0 (none) or uniform in [0.2, 0.6]."""
    return float(rng.uniform(0.2, 0.6)) if rng.random() < config.shadow_probability else 0.0


def cast_shadow(image: np.ndarray, cover: np.ndarray, origin: tuple[int, int], light: Light, strength: float) -> None:
    """Darken image (H, W, 3 uint8, in place) under a blurred copy of the coverage mask
    cover (h, w float32 at pixel origin (x, y)) shifted away from the light."""
    cover_height, cover_width = cover.shape
    size = float(max(cover_height, cover_width))
    towards_light = light.direction[:2] / max(np.linalg.norm(light.direction[:2]), 1e-6)
    shift = -towards_light * size * 0.12
    blur = max(1.0, size * 0.04)
    pad = int(abs(shift).max() + 3 * blur) + 1
    image_height, image_width = image.shape[:2]
    x0, y0 = max(origin[0] - pad, 0), max(origin[1] - pad, 0)
    x1, y1 = min(origin[0] + cover_width + pad, image_width), min(origin[1] + cover_height + pad, image_height)
    # Shift and blur at quarter resolution (the shadow is soft anyway), then scale up.
    downscale = 4
    small_width, small_height = max((x1 - x0) // downscale, 1), max((y1 - y0) // downscale, 1)
    warp = np.float32([[1 / downscale, 0, (origin[0] - x0 + shift[0]) / downscale],
                       [0, 1 / downscale, (origin[1] - y0 + shift[1]) / downscale]])
    small = cv2.warpAffine(cover, warp, (small_width, small_height), flags=cv2.INTER_LINEAR)
    small = cv2.GaussianBlur(small, (0, 0), max(blur / downscale, 0.5))
    mask = cv2.resize(small, (x1 - x0, y1 - y0), interpolation=cv2.INTER_LINEAR)
    region = image[y0:y1, x0:x1].astype(np.float32)
    region *= (1.0 - strength * mask)[:, :, None]
    image[y0:y1, x0:x1] = region.astype(np.uint8)
