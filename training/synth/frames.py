"""Full frames with 0 to 3 hands of any size (about 30 px up to most of the frame) for
detector training, each with its tight box, keypoints and visibility."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from training.sample import Sample
from training.synth.anatomy import HAND_LENGTH
from training.synth.backgrounds import sample_background
from training.synth.camera import PinholeCamera, axis_angle
from training.synth.synth_config import SynthConfig
from training.synth.degrade import degrade
from training.synth.geometry import FOREARM_LENGTH, HandGeometry, build_geometry
from training.synth.kinematics import forward_kinematics
from training.synth.labels import annotate
from training.synth.scene import Rendered, SceneHand, analytic_box, make_hand, place, render_scene
from training.synth.shadow import sample_shadow

MAX_ARM_LENGTH = 0.75
"""Longest straight arm (forearm and upper arm, metres) drawn to reach the frame's border."""

MAX_OVERLAP = 0.3
"""Largest intersection-over-smaller-box allowed between two placed hands."""


def _overlap(box: np.ndarray, other: np.ndarray) -> float:
    """Intersection area of two boxes (4,) x1, y1, x2, y2 over the smaller box's area."""
    overlap_width = min(box[2], other[2]) - max(box[0], other[0])
    overlap_height = min(box[3], other[3]) - max(box[1], other[1])
    if overlap_width <= 0 or overlap_height <= 0:
        return 0.0
    smaller = min((box[2] - box[0]) * (box[3] - box[1]), (other[2] - other[0]) * (other[3] - other[1]))
    return float(overlap_width * overlap_height / max(smaller, 1e-6))


def arm_towards_border(rng: np.random.Generator, hand: SceneHand, centre_px: tuple[float, float], depth: float,
                       cam: PinholeCamera) -> tuple[np.ndarray, float]:
    """Orientation (3, 3) for a hand at pixel centre_px and depth (metres) whose arm runs
    towards a near border of the frame (the person is outside the picture), tilted
    towards or away from the camera, with a random roll about the arm (palm, back and
    side views); and the arm length (metres, before hand scaling) that reaches the border."""
    width, height = cam.width, cam.height
    centre_x, centre_y = centre_px

    def reach(angle: float) -> float:
        step_x, step_y = np.cos(angle), np.sin(angle)
        pixels_to_border_x = ((width if step_x > 0 else 0) - centre_x) / step_x if abs(step_x) > 1e-6 else np.inf
        pixels_to_border_y = ((height if step_y > 0 else 0) - centre_y) / step_y if abs(step_y) > 1e-6 else np.inf
        return float(min(pixels_to_border_x, pixels_to_border_y))

    angle = min(rng.uniform(0, 2 * np.pi, size=4), key=reach)
    elevation = rng.uniform(-0.6, 0.9)
    target = np.array([np.cos(angle) * np.cos(elevation), np.sin(angle) * np.cos(elevation), np.sin(elevation)])
    local = forward_kinematics(hand.shape, hand.pose).forearm_dir
    axis = np.cross(local, target)
    align = axis_angle(axis, float(np.arccos(np.clip(local @ target, -1.0, 1.0))))
    rotation = axis_angle(target, rng.uniform(0, 2 * np.pi)) @ align
    needed = reach(angle) * depth / cam.focal / max(np.cos(elevation), 0.3) * (1.0 + max(np.sin(elevation), 0.0))
    scale = hand.shape.length / HAND_LENGTH
    return rotation, float(np.clip(1.2 * needed / scale, FOREARM_LENGTH, MAX_ARM_LENGTH))


def with_arm(hand: SceneHand, arm_length: float) -> HandGeometry:
    """The hand's local geometry rebuilt with an arm of arm_length metres (if it has an arm)."""
    if not hand.forearm:
        return hand.geometry
    skeleton = forward_kinematics(hand.shape, hand.pose)
    return build_geometry(hand.shape, skeleton, forearm=True, sleeve_start=hand.sleeve_start, arm_length=arm_length)


def render_frame(rng: np.random.Generator, config: SynthConfig, background_files: list[Path] | None = None) -> Sample:
    """One frame_size frame with 0-3 hands (weights config.hand_count_weights)."""
    return render_frame_scene(rng, config, background_files)[0]


def render_frame_scene(rng: np.random.Generator, config: SynthConfig,
                       background_files: list[Path] | None = None) -> tuple[Sample, Rendered, list[HandGeometry]]:
    """render_frame plus the buffers (Rendered, before camera effects) and every placed
    hand's geometry in camera coordinates (annotations skip hands hidden almost entirely)."""
    width, height = config.frame_size
    focal = rng.uniform(*config.focal_range) * width / 640.0
    cam = PinholeCamera(focal, (width - 1) / 2.0, (height - 1) / 2.0, width, height)
    weights = np.asarray(config.hand_count_weights, dtype=np.float64)
    count = int(rng.choice(4, p=weights / weights.sum()))
    log_min_size, log_max_size = np.log(config.min_hand_px), np.log(config.max_hand_fraction * min(width, height))
    geoms, materials, sides, boxes = [], [], [], []
    for _ in range(count):
        hand = make_hand(rng, config)
        for _attempt in range(8):
            size = float(np.exp(log_min_size + (log_max_size - log_min_size) * rng.random() ** 0.75))
            depth = focal * hand.shape.length / size
            centre_x, centre_y = rng.uniform(0.05, 0.95) * width, rng.uniform(0.05, 0.95) * height
            centre = np.array([(centre_x - cam.cx) * depth / focal, (centre_y - cam.cy) * depth / focal, depth])
            rotation, arm = arm_towards_border(rng, hand, (centre_x, centre_y), depth, cam)
            geom = place(with_arm(hand, arm), rotation, centre)
            box = analytic_box(geom, cam)
            if box is None or box[2] < 4 or box[3] < 4 or box[0] > width - 4 or box[1] > height - 4:
                continue
            if all(_overlap(box, placed) <= MAX_OVERLAP for placed in boxes):
                geoms.append(geom)
                materials.append(hand.material)
                sides.append(hand.shape.handedness)
                boxes.append(box)
                break
    background = sample_background(rng, height, width, background_files, config.distractor_probability)
    rendered = render_scene(cam, geoms, materials, background, rng, shadow=sample_shadow(rng, config))
    hands = annotate(rendered, cam, geoms, sides, min_pixels=12)
    return Sample(degrade(rendered.image, rng, config.degrade), hands, "synth:frames"), rendered, geoms
