"""Camera effects applied to a finished image: exposure and white balance, motion and
defocus blur, sensor noise, JPEG artefacts."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from training.synth.textures import window


@dataclass
class DegradeConfig:
    """Probabilities and strengths of each camera effect."""

    exposure_probability: float = 0.7
    motion_blur_probability: float = 0.2
    defocus_probability: float = 0.2
    noise_probability: float = 0.6
    jpeg_probability: float = 0.5
    low_light_probability: float = 0.0
    max_noise_sigma: float = 10.0
    max_motion_px: int = 9
    jpeg_quality: tuple[int, int] = (30, 95)


def motion_kernel(length: int, angle_rad: float) -> np.ndarray:
    """Normalised line kernel (length x length float32) for motion blur along angle_rad."""
    kernel = np.zeros((length, length), np.float32)
    centre = (length - 1) / 2.0
    half_x, half_y = np.cos(angle_rad) * centre, np.sin(angle_rad) * centre
    start = (int(round(centre - half_x)), int(round(centre - half_y)))
    end = (int(round(centre + half_x)), int(round(centre + half_y)))
    cv2.line(kernel, start, end, 1.0, 1, cv2.LINE_AA)
    return kernel / kernel.sum()


def low_light(image: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A dim, noisy version of image (H, W, 3) uint8 BGR: gain 0.15-0.5, a blue or warm
    cast, and shot noise growing as the light falls. Same shape and dtype."""
    gain = rng.uniform(0.15, 0.5)
    cast = np.array([rng.uniform(0.9, 1.2), 1.0, rng.uniform(0.8, 1.1)], np.float32)
    dim = image.astype(np.float32) * (gain * cast)
    sigma = np.float32(rng.uniform(2.0, 8.0) / np.sqrt(gain))
    dim += window("gaussian", rng, image.shape[0], image.shape[1]) * sigma
    return np.clip(dim, 0, 255).astype(np.uint8)


def degrade(image: np.ndarray, rng: np.random.Generator, config: DegradeConfig | None = None) -> np.ndarray:
    """Return a degraded copy of image (H, W, 3) uint8 BGR; the geometry is unchanged."""
    cfg = config or DegradeConfig()
    img = image
    if rng.random() < cfg.exposure_probability:
        gain = np.array([rng.uniform(0.85, 1.15), 1.0, rng.uniform(0.85, 1.15)]) * rng.uniform(0.6, 1.4)
        gamma = rng.uniform(0.75, 1.35)
        lut = np.clip(((np.arange(256) / 255.0) ** gamma)[:, None] * gain[None, :] * 255.0, 0, 255)
        img = cv2.LUT(img, lut.astype(np.uint8).reshape(256, 1, 3))
    if cfg.low_light_probability and rng.random() < cfg.low_light_probability:
        img = low_light(img, rng)
    if rng.random() < cfg.motion_blur_probability:
        length = int(rng.integers(3, cfg.max_motion_px + 1)) | 1
        img = cv2.filter2D(img, -1, motion_kernel(length, rng.uniform(0, np.pi)))
    if rng.random() < cfg.defocus_probability:
        img = cv2.GaussianBlur(img, (0, 0), rng.uniform(0.6, 1.8))
    if rng.random() < cfg.noise_probability:
        sigma = rng.uniform(1.0, cfg.max_noise_sigma)
        noise = window("gaussian", rng, img.shape[0], img.shape[1]) * np.float32(sigma)
        img = cv2.add(img, noise, dtype=cv2.CV_8U)
    if rng.random() < cfg.jpeg_probability:
        quality = int(rng.integers(cfg.jpeg_quality[0], cfg.jpeg_quality[1] + 1))
        ok, encoded = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, quality])
        if ok:
            img = cv2.imdecode(encoded, cv2.IMREAD_COLOR)
    return img if img is not image else image.copy()
