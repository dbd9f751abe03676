"""Sequences: one or two hands that move, turn and change pose smoothly over N frames,
in front of a fixed background. The runtime's ``demo`` source, its benchmark and the
tracking / jitter tests use them.

Motion: the pose eases between key poses (held a while, then blended with a smoothstep);
orientation, position and size follow sums of slow sinusoids, kept in ranges that
leave the whole hand in view (hand length 182-288 px at 640x480).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from training.sample import Sample
from training.synth.appearance import sample_light
from training.synth.backgrounds import sample_background
from training.synth.camera import PinholeCamera, axis_angle
from training.synth.synth_config import SynthConfig
from training.synth.geometry import build_geometry
from training.synth.kinematics import forward_kinematics
from training.synth.pose_library import NAMED_POSES
from training.synth.labels import annotate
from training.synth.scene import make_hand, place, render_scene

DEMO_POSES = ("open", "relaxed", "point", "pinch", "ok", "fist", "thumbs_up", "count_2", "count_3",
              "count_4", "claw", "grasp", "rock", "count_6", "half_fist", "flat")
"""Key poses a sequence walks through."""

SEQUENCE_ARM = 0.5
"""Metres of arm below the hand, enough to leave the frame."""
FRAMES_PER_KEY = (24, 48)
HOLD_FRACTION = 0.35


@dataclass
class _Track:
    """Smooth trajectory parameters of one hand."""

    keys: np.ndarray          # (K, NUM_DOF) key poses
    key_frames: np.ndarray    # (K,) frame index of each key
    base: np.ndarray          # (3, 3) rotation at rest
    amplitude: np.ndarray     # (3,) radians, rotation amplitudes about x, y, z
    period: np.ndarray        # (6,) frames: 3 rotation, 2 position, 1 size
    phase: np.ndarray         # (6,)
    centre: np.ndarray        # (2,) pixels
    travel: np.ndarray        # (2,) pixels amplitude
    size: tuple[float, float]  # hand length range, pixels


def _smoothstep(x: np.ndarray | float) -> np.ndarray | float:
    """3x^2 - 2x^3 of x clipped to [0, 1]: 0 at 0, 1 at 1, flat at both ends."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x)


def _pose_at(track: _Track, frame: int) -> np.ndarray:
    """Pose (NUM_DOF,) degrees at frame: the current key pose, held, then eased into the next."""
    key = int(np.searchsorted(track.key_frames, frame, side="right") - 1)
    key = min(max(key, 0), len(track.keys) - 2)
    span = track.key_frames[key + 1] - track.key_frames[key]
    progress = (frame - track.key_frames[key]) / span
    blend = _smoothstep((progress - HOLD_FRACTION) / (1.0 - HOLD_FRACTION))
    return track.keys[key] * (1 - blend) + track.keys[key + 1] * blend


def _wave(track: _Track, frame: int, channel: int) -> float:
    """Sinusoid in [-1, 1] of motion channel (0-2 rotation, 3-4 position, 5 size) at frame."""
    return float(np.sin(2 * np.pi * frame / track.period[channel] + track.phase[channel]))


def _make_track(rng: np.random.Generator, num_frames: int, width: int, height: int, side: int,
                num_hands: int) -> _Track:
    key_count = num_frames // FRAMES_PER_KEY[0] + 2
    names = [DEMO_POSES[int(rng.integers(len(DEMO_POSES)))] for _ in range(key_count)]
    keys = np.array([NAMED_POSES[name] for name in names])
    steps = rng.integers(FRAMES_PER_KEY[0], FRAMES_PER_KEY[1] + 1, size=key_count)
    key_frames = np.concatenate([[0], np.cumsum(steps[:-1])])
    # Hand up, palm or back to the camera (local y up -> image up; palm faces the camera).
    base = np.diag([1.0, -1.0, -1.0])
    if rng.random() < 0.5:
        base = axis_angle([0, 1, 0], np.pi) @ base
    base = axis_angle([0, 0, 1], rng.normal(0, 0.3)) @ base
    short = min(width, height)
    size = (max(80.0, 0.38 * short), min(300.0, 0.6 * short))
    margin = 0.65 * size[1]
    slot = width / num_hands
    centre = np.array([slot * (side + 0.5), height / 2.0])
    travel = np.maximum(np.array([slot / 2.0 - margin, height / 2.0 - margin]), 0.0)
    return _Track(
        keys, key_frames, base,
        amplitude=np.deg2rad([rng.uniform(8, 20), rng.uniform(10, 30), rng.uniform(10, 30)]),
        period=rng.uniform(80, 220, size=6), phase=rng.uniform(0, 2 * np.pi, size=6),
        centre=centre, travel=travel, size=size,
    )


def render_sequence(num_frames: int, seed: int = 0, size: tuple[int, int] = (640, 480), num_hands: int = 1,
                    config: SynthConfig | None = None) -> Iterator[Sample]:
    """Yield num_frames Samples (size = (width, height)) of num_hands (1 or 2) hands moving smoothly.

    Deterministic for a seed. Each Sample's image is H x W x 3 uint8 BGR; hands carry
    keypoints, visibility, tight boxes, handedness and 3D keypoints.
    """
    if num_frames < 0:
        raise ValueError(f"num_frames must be >= 0, got {num_frames}")
    if num_hands not in (1, 2):
        raise ValueError(f"num_hands must be 1 or 2, got {num_hands}")
    width, height = size
    cfg = config or SynthConfig()
    rng = np.random.default_rng([seed, 0x5E0])
    cam = PinholeCamera(0.9 * width, (width - 1) / 2.0, (height - 1) / 2.0, width, height)
    background = sample_background(rng, height, width, None, distractor_probability=0.2)
    light = sample_light(rng, background.reshape(-1, 3)[::97].mean(axis=0) / 255.0)
    first = "left" if rng.random() < 0.5 else "right"
    sides = [first, "right" if first == "left" else "left"][:num_hands]
    hands = [make_hand(rng, cfg, pose=NAMED_POSES["open"], handedness=side) for side in sides]
    tracks = [_make_track(rng, max(num_frames, 1), width, height, i, num_hands) for i in range(num_hands)]
    pad = 16
    grain = rng.standard_normal((height + pad, width + pad), dtype=np.float32) * rng.uniform(1.0, 3.0)
    noise = grain.astype(np.int16)
    shading_seed = int(rng.integers(2**31))
    for frame in range(num_frames):
        geoms = []
        for hand, track in zip(hands, tracks):
            pose = _pose_at(track, frame)
            geom = build_geometry(hand.shape, forward_kinematics(hand.shape, pose),
                                  forearm=True, sleeve_start=hand.sleeve_start, arm_length=SEQUENCE_ARM)
            rotation = (axis_angle([0, 0, 1], track.amplitude[2] * _wave(track, frame, 2))
                        @ axis_angle([0, 1, 0], track.amplitude[1] * _wave(track, frame, 1))
                        @ axis_angle([1, 0, 0], track.amplitude[0] * _wave(track, frame, 0)) @ track.base)
            length = track.size[0] + (track.size[1] - track.size[0]) * 0.5 * (1 + _wave(track, frame, 5))
            depth = cam.focal * hand.shape.length / length
            centre_x = track.centre[0] + track.travel[0] * _wave(track, frame, 3)
            centre_y = track.centre[1] + track.travel[1] * _wave(track, frame, 4)
            centre = np.array([(centre_x - cam.cx) * depth / cam.focal, (centre_y - cam.cy) * depth / cam.focal, depth])
            geoms.append(place(geom, rotation, centre))
        materials = [hand.material for hand in hands]
        rendered = render_scene(cam, geoms, materials, background, np.random.default_rng(shading_seed), light)
        grain_y, grain_x = (frame * 7) % pad, (frame * 11) % pad
        grain = noise[grain_y : grain_y + height, grain_x : grain_x + width, None]
        image = np.clip(rendered.image.astype(np.int16) + grain, 0, 255).astype(np.uint8)
        yield Sample(image, annotate(rendered, cam, geoms, sides), "synth:sequence")
