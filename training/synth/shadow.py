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
    h, w = cover.shape
    size = float(max(h, w))
    d = light.direction[:2] / max(np.linalg.norm(light.direction[:2]), 1e-6)
    shift = -d * size * 0.12
    blur = max(1.0, size * 0.04)
    pad = int(abs(shift).max() + 3 * blur) + 1
    H, W = image.shape[:2]
    x0, y0 = max(origin[0] - pad, 0), max(origin[1] - pad, 0)
    x1, y1 = min(origin[0] + w + pad, W), min(origin[1] + h + pad, H)
    # Shift and blur at quarter resolution (the shadow is soft anyway), then scale up.
    q = 4
    sw, sh = max((x1 - x0) // q, 1), max((y1 - y0) // q, 1)
    m = np.float32([[1 / q, 0, (origin[0] - x0 + shift[0]) / q], [0, 1 / q, (origin[1] - y0 + shift[1]) / q]])
    small = cv2.warpAffine(cover, m, (sw, sh), flags=cv2.INTER_LINEAR)
    small = cv2.GaussianBlur(small, (0, 0), max(blur / q, 0.5))
    mask = cv2.resize(small, (x1 - x0, y1 - y0), interpolation=cv2.INTER_LINEAR)
    region = image[y0:y1, x0:x1].astype(np.float32)
    region *= (1.0 - strength * mask)[:, :, None]
    image[y0:y1, x0:x1] = region.astype(np.uint8)
