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
    scale_position = rng.uniform(0.0, len(MONK_RGB) - 1.0)
    anchor = min(int(scale_position), len(MONK_RGB) - 2)
    rgb = MONK_RGB[anchor] + (MONK_RGB[anchor + 1] - MONK_RGB[anchor]) * (scale_position - anchor)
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
    direction = rng.normal(size=3)
    direction[2] = -abs(direction[2]) - 0.3
    direction /= np.linalg.norm(direction)
    warmth = rng.uniform(-1.0, 1.0)
    colour = np.array([1.0 + 0.15 * warmth, 1.0, 1.0 - 0.15 * warmth]) * rng.uniform(0.75, 1.15)
    ambient_level = rng.uniform(0.25, 0.55)
    ambient = np.full(3, ambient_level)
    if background_mean is not None:
        ambient = ambient * (0.7 + 0.6 * background_mean / max(float(background_mean.mean()), 1e-3) * 0.5)
    return Light(direction, colour, ambient)


def _prim_tables(prim_hand: np.ndarray, prim_kind: np.ndarray, materials: list[Material]) -> dict:
    """Per-primitive shading constants, each with one extra last row for empty pixels."""
    prim_materials = [materials[hand] for hand in prim_hand]
    sleeve = prim_kind == KIND_SLEEVE
    glove = np.array([material.glove for material in prim_materials], bool)

    def table(values, empty) -> np.ndarray:
        """(P + 1,) scalars or (3, P + 1) colour planes."""
        stacked = np.concatenate([np.asarray(values, np.float32), np.asarray([empty], np.float32)])
        return np.ascontiguousarray(stacked.T) if stacked.ndim == 2 else stacked

    sleeves = [material.sleeve for material in prim_materials]
    dorsal = np.where(sleeve[:, None], sleeves, [material.skin for material in prim_materials])
    palm = np.where(sleeve[:, None], sleeves, [material.palm for material in prim_materials])
    return {
        "dorsal": table(dorsal, np.zeros(3)),
        "palm_minus_dorsal": table(palm - dorsal, np.zeros(3)),
        "nail": table([material.nail for material in prim_materials], np.zeros(3)),
        "nail_ok": table((prim_kind == KIND_DISTAL) & ~glove, 0.0),
        "specular": table(np.where(sleeve, 0.02, [material.specular for material in prim_materials]), 0.0),
        "texture": table(np.where(sleeve, 0.1, [material.texture for material in prim_materials]), 0.0),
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
    height, width = y1 - y0, x1 - x0
    prim = canvas.prim[y0:y1, x0:x1]
    cover = prim >= 0
    flat = np.flatnonzero(cover)
    ids = np.take(prim, flat).astype(np.intp)
    tables = _prim_tables(prim_hand, prim_kind, materials)
    smooth_x, smooth_y = _smooth_normals(canvas.normal_x[y0:y1, x0:x1], canvas.normal_y[y0:y1, x0:x1], cover)
    normal_x, normal_y = np.take(smooth_x, flat), np.take(smooth_y, flat)
    normal_z = -np.sqrt(np.maximum(1.0 - normal_x * normal_x - normal_y * normal_y, 0.0))
    along = np.take(canvas.axis_position[y0:y1, x0:x1], flat)
    palmar = prim_palmar.astype(np.float32)
    facing = (normal_x * np.take(palmar[:, 0], ids) + normal_y * np.take(palmar[:, 1], ids)
              + normal_z * np.take(palmar[:, 2], ids))

    palm_weight = np.clip((facing + 0.15) * 2.0, 0.0, 1.0)
    # Colours are channel-planar (3, N) so that per-channel constants broadcast fast.
    albedo = np.take(tables["dorsal"], ids, axis=1)
    albedo += np.take(tables["palm_minus_dorsal"], ids, axis=1) * palm_weight
    nail_weight = np.clip((-facing - 0.5) / 0.12, 0.0, 1.0) * np.clip((along - 0.4) / 0.08, 0.0, 1.0)
    nail_weight *= np.take(tables["nail_ok"], ids)
    if nail_weight.any():
        # Nail plate, a darker rim at the cuticle and nail fold, a lighter free edge.
        rim = 4.0 * nail_weight * (1.0 - nail_weight)
        free_edge = np.clip((along - 0.88) / 0.06, 0.0, 1.0) * nail_weight * 0.6
        albedo += (np.take(tables["nail"], ids, axis=1) - albedo) * nail_weight
        albedo *= 1.0 - 0.25 * rim
        albedo += (0.92 - albedo) * free_edge
    # Skin mottling, and redder fingertips (more blood near the surface).
    mottling = np.take(window("skin", rng, height, width), flat)
    tip_redness = np.clip((along - 0.3) * 0.35, 0.0, 0.25) * np.take(tables["tip_red"], ids)
    # Flexion creases on the palmar side of each finger joint (the proximal end of a phalanx).
    crease = np.maximum(1.0 - along * 12.0, 0.0) * palm_weight * np.take(tables["creased"], ids)
    albedo *= (1.0 + np.take(tables["texture"], ids) * mottling - 0.25 * crease) - tip_redness * TIP_REDDENING

    light_dir = light.direction.astype(np.float32)
    diffuse = np.clip((normal_x * light_dir[0] + normal_y * light_dir[1] + normal_z * light_dir[2] + 0.25) / 1.25,
                      0.0, 1.0)
    half_vector = light_dir + np.array([0, 0, -1], np.float32)
    half_vector /= np.linalg.norm(half_vector)
    half_cos = np.clip(normal_x * half_vector[0] + normal_y * half_vector[1] + normal_z * half_vector[2], 0.0, 1.0)
    # Blinn-Phong lobes of fixed width (powers by squaring): broad for skin, sharp for nails.
    half_cos8 = half_cos * half_cos
    half_cos8 *= half_cos8
    half_cos8 *= half_cos8
    specular = np.take(tables["specular"], ids) * half_cos8
    if nail_weight.any():
        half_cos32 = half_cos8 * half_cos8
        specular += 0.5 * nail_weight * half_cos32 * half_cos32
    group_table = np.append(prim_group, np.uint8(255)).astype(np.uint8)
    groups = np.take(group_table, np.where(cover, prim, np.int16(len(prim_group))))
    shadow = np.take(_crevice_shadow(canvas.depth[y0:y1, x0:x1], cover, groups), flat)
    light_colour = light.colour.astype(np.float32)[:, None]
    lighting = diffuse * light_colour
    lighting += light.ambient.astype(np.float32)[:, None]
    albedo *= lighting
    albedo += specular * light_colour
    albedo *= shadow
    planes = np.zeros((3, height * width), np.float32)
    planes[:, flat] = albedo
    colour = cv2.merge([plane.reshape(height, width) for plane in planes])
    return colour, cover.astype(np.float32), (x0, y0, x1, y1)


def _smooth_normals(normal_x: np.ndarray, normal_y: np.ndarray, cover: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Normals (h, w) float32 blurred over covered pixels only (normalised convolution),
    which hides the seams where primitives meet; the kernel grows with the drawn area."""
    kernel_size = int(np.clip(0.035 * max(normal_x.shape), 3, 11)) | 1
    covered = cover.astype(np.float32)
    weight = cv2.GaussianBlur(covered, (kernel_size, kernel_size), 0) + 1e-4
    blurred_x = cv2.GaussianBlur(normal_x * covered, (kernel_size, kernel_size), 0) / weight
    blurred_y = cv2.GaussianBlur(normal_y * covered, (kernel_size, kernel_size), 0) / weight
    norm = np.maximum(np.sqrt(blurred_x * blurred_x + blurred_y * blurred_y), 1.0)
    return blurred_x / norm, blurred_y / norm


def _crevice_shadow(depth: np.ndarray, cover: np.ndarray, groups: np.ndarray) -> np.ndarray:
    """Darkening (h, w) float32 in (0, 1] where a surface lies just behind a nearer one
    of another body part (between fingers, under a curled finger): a cheap
    ambient-occlusion term. groups: (h, w) uint8 part per pixel, 255 where empty."""
    depth_or_far = np.where(cover, depth, np.float32(10.0)).astype(np.float32)
    kernel = np.ones((5, 5), np.uint8)
    near = cv2.erode(depth_or_far, kernel)
    border = cv2.dilate(groups, kernel) != cv2.erode(groups, kernel)
    gap = np.where(border, np.clip((depth_or_far - near) / 0.012, 0.0, 1.0), np.float32(0.0))
    gap = cv2.blur(gap, (5, 5))
    return 1.0 - 0.45 * gap
