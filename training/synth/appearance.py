"""Skin tones, materials (skin, nails, gloves, sleeves), lights and the shader.

Colours are BGR floats in [0, 1]. Skin tones span the ten Monk Skin Tone anchors
(from very light to very dark); palms are lighter than the back of the hand, more so
for darker skin.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from training.synth.geometry import KIND_DISTAL, KIND_FINGER, KIND_SLEEVE
from training.synth.raster import Canvas
from training.synth.textures import window

MONK_RGB = np.array(
    [
        [0xF6, 0xED, 0xE4], [0xF3, 0xE7, 0xDB], [0xF7, 0xEA, 0xD0], [0xEA, 0xDA, 0xBA], [0xD7, 0xBD, 0x96],
        [0xA0, 0x7E, 0x56], [0x82, 0x5C, 0x43], [0x60, 0x41, 0x34], [0x3A, 0x31, 0x2A], [0x29, 0x24, 0x20],
    ],
    dtype=np.float64,
) / 255.0
"""Monk Skin Tone scale, RGB, light to dark."""

TIP_REDDENING = np.array([[0.5], [0.35], [-0.05]], np.float32)
"""Per-channel (B, G, R) albedo loss at full fingertip redness."""
PALM_TINT_BGR = np.array([150, 165, 225]) / 255.0
NAIL_TINT_BGR = np.array([185, 190, 230]) / 255.0


@dataclass
class Material:
    """Surface colours of one hand (BGR floats): skin (back of the hand), palm (palmar side), nail,
    sleeve; specular strength; texture strength; glove: no nails, one colour."""

    skin: np.ndarray
    palm: np.ndarray
    nail: np.ndarray
    sleeve: np.ndarray
    specular: float
    texture: float
    glove: bool


@dataclass
class Light:
    """Directional light: direction (3,) unit vector from the surface towards the light
    (camera coords), colour (3,) BGR, ambient (3,) BGR."""

    direction: np.ndarray
    colour: np.ndarray
    ambient: np.ndarray


def sample_skin(rng: np.random.Generator) -> np.ndarray:
    """A skin albedo (3,) BGR in [0, 1] anywhere along the Monk scale, with a little
    variation in redness and saturation."""
    pos = rng.uniform(0.0, len(MONK_RGB) - 1.0)
    i = min(int(pos), len(MONK_RGB) - 2)
    rgb = MONK_RGB[i] + (MONK_RGB[i + 1] - MONK_RGB[i]) * (pos - i)
    # The Monk anchors are display swatches; real albedo is more saturated and reddish.
    grey = rgb.mean()
    rgb = grey + (rgb - grey) * rng.uniform(1.0, 1.35)
    rgb = rgb * np.array([1.0, rng.uniform(0.9, 1.0), rng.uniform(0.85, 1.0)]) * rng.uniform(0.85, 1.0)
    return np.clip(rgb[::-1], 0.02, 1.0)


def sample_material(rng: np.random.Generator, glove_probability: float = 0.07) -> Material:
    """Random skin (or glove) material with a random sleeve colour."""
    sleeve = rng.uniform(0.05, 0.9, size=3) * (rng.uniform(0.3, 1.0) if rng.random() < 0.5 else 1.0)
    if rng.random() < glove_probability:
        colour = rng.uniform(0.05, 0.95, size=3) if rng.random() < 0.6 else np.full(3, rng.uniform(0.05, 0.95))
        shiny = rng.random() < 0.4
        return Material(colour, colour, colour, sleeve, 0.5 if shiny else 0.05, 0.05, True)
    skin = sample_skin(rng)
    darkness = 1.0 - float(skin.mean())
    palm = skin + (PALM_TINT_BGR * max(float(skin.max()), 0.45) * 1.15 - skin) * (0.3 + 0.45 * darkness)
    dorsal = skin * np.array([0.93, 0.96, 0.98]) * rng.uniform(0.9, 1.0)
    nail = skin + (NAIL_TINT_BGR * max(float(skin.max()), 0.6) * 1.1 - skin) * rng.uniform(0.5, 0.75)
    return Material(np.clip(dorsal, 0, 1), np.clip(palm, 0, 1), np.clip(nail, 0, 1), sleeve,
                    rng.uniform(0.03, 0.15), rng.uniform(0.05, 0.14), False)


def sample_light(rng: np.random.Generator, background_mean: np.ndarray | None = None) -> Light:
    """A directional light from the camera's half space with a tinted colour; the
    ambient term leans towards the background's mean colour (BGR in [0, 1])."""
    d = rng.normal(size=3)
    d[2] = -abs(d[2]) - 0.3
    d /= np.linalg.norm(d)
    temp = rng.uniform(-1.0, 1.0)
    colour = np.array([1.0 + 0.15 * temp, 1.0, 1.0 - 0.15 * temp]) * rng.uniform(0.75, 1.15)
    amb_level = rng.uniform(0.25, 0.55)
    ambient = np.full(3, amb_level)
    if background_mean is not None:
        ambient = ambient * (0.7 + 0.6 * background_mean / max(float(background_mean.mean()), 1e-3) * 0.5)
    return Light(d, colour, ambient)


def _prim_tables(prim_hand: np.ndarray, prim_kind: np.ndarray, materials: list[Material]) -> dict:
    """Per-primitive shading constants, each with one extra last row for empty pixels."""
    mats = [materials[h] for h in prim_hand]
    sleeve = prim_kind == KIND_SLEEVE
    glove = np.array([m.glove for m in mats], bool)

    def table(values, empty) -> np.ndarray:
        """(P + 1,) scalars or (3, P + 1) colour planes."""
        t = np.concatenate([np.asarray(values, np.float32), np.asarray([empty], np.float32)])
        return np.ascontiguousarray(t.T) if t.ndim == 2 else t

    dorsal = np.where(sleeve[:, None], [m.sleeve for m in mats], [m.skin for m in mats])
    palm = np.where(sleeve[:, None], [m.sleeve for m in mats], [m.palm for m in mats])
    return {
        "dorsal": table(dorsal, np.zeros(3)),
        "palm_minus_dorsal": table(palm - dorsal, np.zeros(3)),
        "nail": table([m.nail for m in mats], np.zeros(3)),
        "nail_ok": table((prim_kind == KIND_DISTAL) & ~glove, 0.0),
        "specular": table(np.where(sleeve, 0.02, [m.specular for m in mats]), 0.0),
        "texture": table(np.where(sleeve, 0.1, [m.texture for m in mats]), 0.0),
        "tip_red": table((prim_kind == KIND_DISTAL) & ~glove, 0.0),
        "creased": table(((prim_kind == KIND_DISTAL) | (prim_kind == KIND_FINGER)) & ~glove, 0.0),
    }


def shade(canvas: Canvas, prim_hand: np.ndarray, prim_kind: np.ndarray, prim_palmar: np.ndarray,
          prim_group: np.ndarray, materials: list[Material], light: Light,
          rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, tuple[int, int, int, int]]:
    """Colour of every covered pixel inside canvas.bounds.

    prim_hand (P,) hand index per primitive id, prim_kind (P,), prim_palmar (P, 3),
    prim_group (P,) uint8 body part (finger chain, palm, arm) for crease shadows.
    Returns (colour (h, w, 3) float32 BGR in [0, 1], zero where empty; coverage (h, w)
    float32 0/1; window (x0, y0, x1, y1)).
    """
    x0, y0, x1, y1 = canvas.bounds
    h, w = y1 - y0, x1 - x0
    prim = canvas.prim[y0:y1, x0:x1]
    cover = prim >= 0
    flat = np.flatnonzero(cover)
    ids = np.take(prim, flat).astype(np.intp)
    tab = _prim_tables(prim_hand, prim_kind, materials)
    snx, sny = _smooth_normals(canvas.normal_x[y0:y1, x0:x1], canvas.normal_y[y0:y1, x0:x1], cover)
    nx, ny = np.take(snx, flat), np.take(sny, flat)
    nz = -np.sqrt(np.maximum(1.0 - nx * nx - ny * ny, 0.0))
    t = np.take(canvas.axis_position[y0:y1, x0:x1], flat)
    pal = prim_palmar.astype(np.float32)
    facing = nx * np.take(pal[:, 0], ids) + ny * np.take(pal[:, 1], ids) + nz * np.take(pal[:, 2], ids)

    w_palm = np.clip((facing + 0.15) * 2.0, 0.0, 1.0)
    # Colours are channel-planar (3, N) so that per-channel constants broadcast fast.
    albedo = np.take(tab["dorsal"], ids, axis=1)
    albedo += np.take(tab["palm_minus_dorsal"], ids, axis=1) * w_palm
    w_nail = np.clip((-facing - 0.5) / 0.12, 0.0, 1.0) * np.clip((t - 0.4) / 0.08, 0.0, 1.0)
    w_nail *= np.take(tab["nail_ok"], ids)
    if w_nail.any():
        # Nail plate, a darker rim at the cuticle and nail fold, a lighter free edge.
        rim = 4.0 * w_nail * (1.0 - w_nail)
        free_edge = np.clip((t - 0.88) / 0.06, 0.0, 1.0) * w_nail * 0.6
        albedo += (np.take(tab["nail"], ids, axis=1) - albedo) * w_nail
        albedo *= 1.0 - 0.25 * rim
        albedo += (0.92 - albedo) * free_edge
    # Skin mottling, and redder fingertips (more blood near the surface).
    tex = np.take(window("skin", rng, h, w), flat)
    tip = np.clip((t - 0.3) * 0.35, 0.0, 0.25) * np.take(tab["tip_red"], ids)
    # Flexion creases on the palmar side of each finger joint (the proximal end of a phalanx).
    crease = np.maximum(1.0 - t * 12.0, 0.0) * w_palm * np.take(tab["creased"], ids)
    albedo *= (1.0 + np.take(tab["texture"], ids) * tex - 0.25 * crease) - tip * TIP_REDDENING

    ld = light.direction.astype(np.float32)
    diffuse = np.clip((nx * ld[0] + ny * ld[1] + nz * ld[2] + 0.25) / 1.25, 0.0, 1.0)
    half = ld + np.array([0, 0, -1], np.float32)
    half /= np.linalg.norm(half)
    ndh = np.clip(nx * half[0] + ny * half[1] + nz * half[2], 0.0, 1.0)
    # Blinn-Phong lobes of fixed width (powers by squaring): broad for skin, sharp for nails.
    ndh8 = ndh * ndh
    ndh8 *= ndh8
    ndh8 *= ndh8
    spec = np.take(tab["specular"], ids) * ndh8
    if w_nail.any():
        ndh32 = ndh8 * ndh8
        spec += 0.5 * w_nail * ndh32 * ndh32
    group_table = np.append(prim_group, np.uint8(255)).astype(np.uint8)
    groups = np.take(group_table, np.where(cover, prim, np.int16(len(prim_group))))
    shadow = np.take(_crevice_shadow(canvas.depth[y0:y1, x0:x1], cover, groups), flat)
    lc = light.colour.astype(np.float32)[:, None]
    lighting = diffuse * lc
    lighting += light.ambient.astype(np.float32)[:, None]
    albedo *= lighting
    albedo += spec * lc
    albedo *= shadow
    planes = np.zeros((3, h * w), np.float32)
    planes[:, flat] = albedo
    colour = cv2.merge([planes[0].reshape(h, w), planes[1].reshape(h, w), planes[2].reshape(h, w)])
    return colour, cover.astype(np.float32), (x0, y0, x1, y1)


def _smooth_normals(nx: np.ndarray, ny: np.ndarray, cover: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Normals (h, w) float32 blurred over covered pixels only (normalised convolution),
    which hides the seams where primitives meet; the kernel grows with the drawn area."""
    k = int(np.clip(0.035 * max(nx.shape), 3, 11)) | 1
    c = cover.astype(np.float32)
    weight = cv2.GaussianBlur(c, (k, k), 0) + 1e-4
    bx = cv2.GaussianBlur(nx * c, (k, k), 0) / weight
    by = cv2.GaussianBlur(ny * c, (k, k), 0) / weight
    norm = np.maximum(np.sqrt(bx * bx + by * by), 1.0)
    return bx / norm, by / norm


def _crevice_shadow(depth: np.ndarray, cover: np.ndarray, groups: np.ndarray) -> np.ndarray:
    """Darkening (h, w) float32 in (0, 1] where a surface lies just behind a nearer one
    of another body part (between fingers, under a curled finger): a cheap
    ambient-occlusion term. groups: (h, w) uint8 part per pixel, 255 where empty."""
    d = np.where(cover, depth, np.float32(10.0)).astype(np.float32)
    kernel = np.ones((5, 5), np.uint8)
    near = cv2.erode(d, kernel)
    border = cv2.dilate(groups, kernel) != cv2.erode(groups, kernel)
    gap = np.where(border, np.clip((d - near) / 0.012, 0.0, 1.0), np.float32(0.0))
    gap = cv2.blur(gap, (5, 5))
    return 1.0 - 0.45 * gap
