"""One rendered scene: random hands built, placed in front of a camera, rasterised over
a background and shaded (labels: training/synth/labels.py)."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from training.synth.anatomy import HandShape, sample_shape
from training.synth.appearance import Light, Material, sample_light, sample_material, shade
from training.synth.camera import PinholeCamera
from training.synth.synth_config import SynthConfig
from training.synth.geometry import (
    FOREARM_LENGTH,
    IS_HAND_KIND,
    KIND_FOREARM,
    KIND_KNUCKLE,
    KIND_PALM,
    KIND_SLEEVE,
    HandGeometry,
    build_geometry,
)
from training.synth.kinematics import forward_kinematics
from training.synth.pose_library import sample_pose
from training.synth.raster import Canvas, draw_capsule, draw_face
from training.synth.shadow import cast_shadow

@dataclass
class SceneHand:
    """A hand ready to place: shape, pose (degrees), material, local geometry, whether
    it has a forearm, and the sleeve's start (metres from the wrist, None for a bare
    forearm or no forearm)."""

    shape: HandShape
    pose: np.ndarray
    pose_name: str
    material: Material
    geometry: HandGeometry
    forearm: bool
    sleeve_start: float | None


def make_hand(rng: np.random.Generator, config: SynthConfig, pose: np.ndarray | None = None,
              handedness: str | None = None, shape: HandShape | None = None, material: Material | None = None,
              arm_length: float = FOREARM_LENGTH) -> SceneHand:
    """A random hand (anything not given is sampled); arm_length: see build_geometry."""
    shape = shape or sample_shape(rng, handedness)
    name = "given"
    if pose is None:
        name, pose = sample_pose(rng, config.named_pose_fraction)
    material = material or sample_material(rng, config.glove_probability)
    forearm = rng.random() < config.forearm_probability
    sleeve = float(rng.uniform(0.02, 0.16)) if forearm and rng.random() < config.sleeve_probability else None
    skeleton = forward_kinematics(shape, pose)
    geom = build_geometry(shape, skeleton, forearm=forearm, sleeve_start=sleeve, arm_length=arm_length)
    return SceneHand(shape, pose, name, material, geom, forearm, sleeve)


def palm_centre(geometry: HandGeometry) -> np.ndarray:
    """Mean of the wrist and the four knuckles (3,), the point hands are placed by."""
    return geometry.joints[[0, 5, 9, 13, 17]].mean(axis=0)


def place(geometry: HandGeometry, rotation: np.ndarray, centre: np.ndarray) -> HandGeometry:
    """Geometry rotated about its palm centre and moved so that centre lands at ``centre`` (camera coords)."""
    return geometry.transformed(rotation, centre - rotation @ palm_centre(geometry))


def analytic_box(geometry: HandGeometry, camera: PinholeCamera) -> np.ndarray | None:
    """Box (4,) x1, y1, x2, y2 of the projected hand (palm and fingers, unclipped, pixel
    edges), from the primitives' projected circles; None if the hand is behind the camera."""
    keep = IS_HAND_KIND[geometry.cap_kind]
    centres = np.concatenate([geometry.cap_start[keep], geometry.cap_end[keep], geometry.palm])
    palm_radii = np.full(len(geometry.palm), geometry.palm_half_thickness)
    radii = np.concatenate([geometry.cap_start_radius[keep], geometry.cap_end_radius[keep], palm_radii])
    if np.any(centres[:, 2] <= 0.02):
        return None
    projected = camera.project(centres)
    pixel_radii = camera.focal * radii / centres[:, 2]
    return np.array([(projected[:, 0] - pixel_radii).min(), (projected[:, 1] - pixel_radii).min(),
                     (projected[:, 0] + pixel_radii).max(), (projected[:, 1] + pixel_radii).max()])


def capsule_groups(geometry: HandGeometry) -> np.ndarray:
    """Body part of each capsule (N,) int: 0-4 finger chains (thumb first; the thumb's
    metacarpal joins the palm), 5 palm, knuckles and forearm, 7 sleeve."""
    kind = geometry.cap_kind
    palm_like = (kind == KIND_PALM) | (kind == KIND_KNUCKLE) | (kind == KIND_FOREARM)
    groups = np.where(palm_like, 5, np.where(kind == KIND_SLEEVE, 7, 0))
    groups[:15] = np.arange(15) // 3
    groups[0] = 5
    return groups


@dataclass
class Rendered:
    """Output of render_scene: image (H, W, 3) uint8 BGR before camera effects, the
    canvas, and per primitive id its hand index and kind."""

    image: np.ndarray
    canvas: Canvas
    prim_hand: np.ndarray
    prim_kind: np.ndarray


def render_scene(camera: PinholeCamera, hands: list[HandGeometry], materials: list[Material],
                 background: np.ndarray, rng: np.random.Generator, light: Light | None = None,
                 shadow: float = 0.0) -> Rendered:
    """Rasterise hands (camera coords) over a copy of background and shade them with
    ``light`` (a random light matched to the background when None). shadow in [0, 1]:
    darkness of a soft shadow the hands cast on the background, away from the light."""
    canvas = Canvas(camera.height, camera.width)
    prim_hand, prim_kind, prim_palmar, prim_group = [], [], [], []
    for hand_index, hand in enumerate(hands):
        groups = capsule_groups(hand) + 8 * hand_index
        for capsule in range(len(hand.cap_start)):
            draw_capsule(canvas, camera, hand.cap_start[capsule], hand.cap_end[capsule],
                         float(hand.cap_start_radius[capsule]), float(hand.cap_end_radius[capsule]), len(prim_hand))
            prim_hand.append(hand_index)
            prim_kind.append(hand.cap_kind[capsule])
            prim_palmar.append(hand.cap_palmar[capsule])
        prim_group.extend(groups)
        draw_face(canvas, camera, hand.palm, hand.palm_normal, hand.palm_half_thickness, len(prim_hand))
        prim_hand.append(hand_index)
        prim_kind.append(KIND_PALM)
        prim_palmar.append(hand.palm_normal)
        prim_group.append(5 + 8 * hand_index)
    prim_hand, prim_kind = np.array(prim_hand, np.int32), np.array(prim_kind, np.int32)
    prim_group = np.array(prim_group, np.uint8)
    image = background.copy()
    x0, y0, x1, y1 = canvas.bounds
    if x1 > x0 and y1 > y0:
        if light is None:
            light = sample_light(rng, background.reshape(-1, 3)[::97].mean(axis=0) / 255.0)
        colour, cover, _ = shade(canvas, prim_hand, prim_kind, np.array(prim_palmar), prim_group, materials, light, rng)
        if shadow > 0:
            cast_shadow(image, cover, (x0, y0), light, shadow)
        # Premultiplied edge antialiasing: colour is already zero where nothing was drawn.
        alpha = cv2.blur(cover, (3, 3))
        colour = cv2.blur(np.minimum(colour, 1.0, out=colour), (3, 3))
        keep = 1.0 - alpha
        region = cv2.multiply(image[y0:y1, x0:x1].astype(np.float32), cv2.merge([keep, keep, keep]))
        image[y0:y1, x0:x1] = cv2.convertScaleAbs(cv2.scaleAdd(colour, 255.0, region))
    return Rendered(image, canvas, prim_hand, prim_kind)
