"""Landmark crops: one hand framed exactly as the runtime frames a detected hand
(runtime/crop_framing.py region_from_box with CROP_SCALE), jittered in scale, shift and
rotation, rendered straight at crop resolution."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from runtime.crop_framing import CROP_SCALE, CropRegion, region_from_box
from training.sample import Sample
from training.synth.backgrounds import sample_background
from training.synth.camera import PinholeCamera, crop_camera, random_rotation
from training.synth.synth_config import SynthConfig
from training.synth.degrade import degrade
from training.synth.geometry import HandGeometry
from training.synth.labels import annotate
from training.synth.scene import Rendered, analytic_box, make_hand, place, render_scene
from training.synth.shadow import sample_shadow


def jittered_region(box: np.ndarray, rng: np.random.Generator, config: SynthConfig) -> CropRegion:
    """The runtime's crop region of box with random scale, shift and rotation."""
    scale = CROP_SCALE * float(np.exp(rng.normal(0.0, config.crop_scale_jitter)))
    base = region_from_box(box, scale=scale, angle_deg=float(rng.normal(0.0, config.crop_rotation_deg)))
    shift = rng.normal(0.0, config.crop_shift_jitter, size=2) * base.side
    return CropRegion(base.cx + float(shift[0]), base.cy + float(shift[1]), base.side, base.angle_deg)


def render_crop(rng: np.random.Generator, config: SynthConfig, background_files: list[Path] | None = None) -> Sample:
    """One crop_size x crop_size crop with one labelled hand (keypoints in crop pixels)."""
    return render_crop_scene(rng, config, background_files)[0]


def render_crop_scene(rng: np.random.Generator, config: SynthConfig,
                      background_files: list[Path] | None = None) -> tuple[Sample, Rendered, list[HandGeometry]]:
    """render_crop plus what made it: the z-buffer / primitive buffers (Rendered, before
    camera effects) and the hand's geometry in crop-camera coordinates."""
    width, height = config.frame_size
    focal = rng.uniform(*config.focal_range) * width / 640.0
    frame_cam = PinholeCamera(focal, (width - 1) / 2.0, (height - 1) / 2.0, width, height)
    hand = make_hand(rng, config)
    depth = rng.uniform(*config.crop_distance_range)
    offset = rng.uniform(-0.35, 0.35, size=2) * depth * np.array([width, height]) / focal
    geom = place(hand.geometry, random_rotation(rng), np.array([offset[0], offset[1], depth]))
    box = analytic_box(geom, frame_cam)
    cam, rotation = crop_camera(frame_cam, jittered_region(box, rng, config), config.crop_size)
    geom = geom.transformed(rotation, np.zeros(3))
    size = config.crop_size
    background = sample_background(rng, size, size, background_files, config.distractor_probability)
    rendered = render_scene(cam, [geom], [hand.material], background, rng, shadow=sample_shadow(rng, config))
    hands = annotate(rendered, cam, [geom], [hand.shape.handedness])
    sample = Sample(degrade(rendered.image, rng, config.degrade), hands, f"synth:crops:{hand.pose_name}")
    return sample, rendered, [geom]
