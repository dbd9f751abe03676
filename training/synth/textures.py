"""Fixed noise tiles shared by the renderer (built once from a fixed seed, so every
sample stays deterministic); callers pick a random window with their own generator."""

from __future__ import annotations

from functools import lru_cache

import cv2
import numpy as np

TILE = 512


@lru_cache(maxsize=None)
def gaussian_tile() -> np.ndarray:
    """(TILE, TILE, 3) float32 white Gaussian noise, unit variance."""
    return np.random.default_rng(12345).standard_normal((TILE, TILE, 3)).astype(np.float32)


@lru_cache(maxsize=None)
def skin_tile() -> np.ndarray:
    """(TILE, TILE) float32 skin mottling in about [-1, 1]: blotches plus fine grain."""
    rng = np.random.default_rng(54321)
    coarse = cv2.resize(rng.standard_normal((16, 16)).astype(np.float32), (TILE, TILE), interpolation=cv2.INTER_CUBIC)
    mid = cv2.resize(rng.standard_normal((64, 64)).astype(np.float32), (TILE, TILE), interpolation=cv2.INTER_CUBIC)
    fine = cv2.GaussianBlur(rng.standard_normal((TILE, TILE)).astype(np.float32), (0, 0), 0.8)
    tile = 0.5 * coarse + 0.35 * mid + 0.5 * fine
    return (tile / np.abs(tile).max()).astype(np.float32)


TILES = {"gaussian": gaussian_tile, "skin": skin_tile}


@lru_cache(maxsize=8)
def _wrapped(name: str, reps_y: int, reps_x: int) -> np.ndarray:
    tile = TILES[name]()
    return np.tile(tile, (reps_y, reps_x) + (1,) * (tile.ndim - 2))


def window(name: str, rng: np.random.Generator, height: int, width: int) -> np.ndarray:
    """A height x width view of the tile ``name`` ("gaussian" or "skin") at a random
    offset, wrapping around (the tile repeats when the window is larger).

    Returns float32, (height, width, 3) for "gaussian" and (height, width) for "skin".
    """
    reps = (-(-height // TILE) + 1, -(-width // TILE) + 1)
    big = _wrapped(name, *reps)
    top, left = int(rng.integers(TILE)), int(rng.integers(TILE))
    return big[top : top + height, left : left + width]
