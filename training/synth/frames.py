"""Full frames with 0 to 3 hands of any size (about 30 px up to most of the frame) for
detector training, each with its tight box, keypoints and visibility."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from training.sample import Sample
from training.synth.backgrounds import sample_background
from training.synth.camera import PinholeCamera, axis_angle
from training.synth.synth_config import SynthConfig
from training.synth.degrade import degrade
from training.synth.geometry import FOREARM_LENGTH, HandGeometry, build_geometry
from training.synth.kinematics import forward_kinematics
from training.synth.labels import annotate
from training.synth.scene import Hand, Rendered, analytic_box, make_hand, place, render_scene
from training.synth.shadow import sample_shadow

MAX_ARM_LENGTH = 0.75
"""Longest straight arm (forearm and upper arm, metres) drawn to reach the frame's border."""

MAX_OVERLAP = 0.3
"""Largest intersection-over-smaller-box allowed between two placed hands."""


def _overlap(a: np.ndarray, b: np.ndarray) -> float:
    iw = min(a[2], b[2]) - max(a[0], b[0])
    ih = min(a[3], b[3]) - max(a[1], b[1])
    if iw <= 0 or ih <= 0:
        return 0.0
    smaller = min((a[2] - a[0]) * (a[3] - a[1]), (b[2] - b[0]) * (b[3] - b[1]))
    return float(iw * ih / max(smaller, 1e-6))


def arm_towards_border(rng: np.random.Generator, hand: Hand, centre_px: tuple[float, float], depth: float,
                       cam: PinholeCamera) -> tuple[np.ndarray, float]:
    """Orientation (3, 3) for a hand at pixel centre_px and depth (metres) whose arm runs
    towards a near border of the frame (the person is outside the picture), tilted
    towards or away from the camera, with a random roll about the arm (palm, back and
    side views); and the arm length (metres, before hand scaling) that reaches the border."""
    w, h = cam.width, cam.height
    u, v = centre_px

    def reach(angle: float) -> float:
        dx, dy = np.cos(angle), np.sin(angle)
        tx = ((w if dx > 0 else 0) - u) / dx if abs(dx) > 1e-6 else np.inf
        ty = ((h if dy > 0 else 0) - v) / dy if abs(dy) > 1e-6 else np.inf
        return float(min(tx, ty))

    angle = min(rng.uniform(0, 2 * np.pi, size=4), key=reach)
    elevation = rng.uniform(-0.6, 0.9)
    target = np.array([np.cos(angle) * np.cos(elevation), np.sin(angle) * np.cos(elevation), np.sin(elevation)])
    local = forward_kinematics(hand.shape, hand.pose).forearm_dir
    axis = np.cross(local, target)
    align = axis_angle(axis, float(np.arccos(np.clip(local @ target, -1.0, 1.0))))
    rotation = axis_angle(target, rng.uniform(0, 2 * np.pi)) @ align
    needed = reach(angle) * depth / cam.focal / max(np.cos(elevation), 0.3) * (1.0 + max(np.sin(elevation), 0.0))
    scale = hand.shape.length / 0.19
    return rotation, float(np.clip(1.2 * needed / scale, FOREARM_LENGTH, MAX_ARM_LENGTH))


def with_arm(hand: Hand, arm_length: float) -> HandGeometry:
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
    w, h = config.frame_size
    focal = rng.uniform(*config.focal_range) * w / 640.0
    cam = PinholeCamera(focal, (w - 1) / 2.0, (h - 1) / 2.0, w, h)
    weights = np.asarray(config.hand_count_weights, dtype=np.float64)
    count = int(rng.choice(4, p=weights / weights.sum()))
    lo, hi = np.log(config.min_hand_px), np.log(config.max_hand_fraction * min(w, h))
    geoms, materials, sides, boxes = [], [], [], []
    for _ in range(count):
        hand = make_hand(rng, config)
        for _attempt in range(8):
            size = float(np.exp(lo + (hi - lo) * rng.random() ** 0.75))
            z = focal * hand.shape.length / size
            u, v = rng.uniform(0.05, 0.95) * w, rng.uniform(0.05, 0.95) * h
            centre = np.array([(u - cam.cx) * z / focal, (v - cam.cy) * z / focal, z])
            rotation, arm = arm_towards_border(rng, hand, (u, v), z, cam)
            geom = place(with_arm(hand, arm), rotation, centre)
            box = analytic_box(geom, cam)
            if box is None or box[2] < 4 or box[3] < 4 or box[0] > w - 4 or box[1] > h - 4:
                continue
            if all(_overlap(box, b) <= MAX_OVERLAP for b in boxes):
                geoms.append(geom)
                materials.append(hand.material)
                sides.append(hand.shape.handedness)
                boxes.append(box)
                break
    background = sample_background(rng, h, w, background_files, config.distractor_probability)
    rendered = render_scene(cam, geoms, materials, background, rng, shadow=sample_shadow(rng, config))
    hands = annotate(rendered, cam, geoms, sides, min_pixels=12)
    return Sample(degrade(rendered.image, rng, config.degrade), hands, "synth:frames"), rendered, geoms
