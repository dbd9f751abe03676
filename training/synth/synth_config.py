"""Settings of the synthetic data engine, one dataclass with defaults that suit training."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from runtime.errors import InputError
from training.synth.degrade import DegradeConfig


@dataclass
class SynthConfig:
    """Every knob of the renderer.

    crop_size: side of landmark crops (pixels). frame_size: (width, height) of full frames.
    crop_scale_jitter: sigma of the log of the crop-scale multiplier around CROP_SCALE.
    crop_shift_jitter: sigma of the crop-centre shift, fraction of the crop side.
    crop_rotation_deg: sigma of the crop rotation (degrees).
    hand_count_weights: relative frequency of 0, 1, 2, 3 hands in a frame.
    min_hand_px, max_hand_fraction: hand length in frames from min_hand_px pixels up to
        max_hand_fraction of the frame's shorter side (log scale, leaning to the larger sizes).
    focal_range: focal length (pixels, for a 640-wide frame) range; scaled with width.
    crop_distance_range: camera-to-hand distance (metres) for crops.
    forearm_probability, sleeve_probability, glove_probability: per hand.
    distractor_probability: chance of skin-coloured distractors in a background.
    shadow_probability: chance that the hands cast a soft shadow on the background.
    named_pose_fraction: share of named poses (the rest are random natural poses).
    degrade: camera effects.
    """

    crop_size: int = 256
    frame_size: tuple[int, int] = (640, 480)
    crop_scale_jitter: float = 0.10
    crop_shift_jitter: float = 0.05
    crop_rotation_deg: float = 15.0
    hand_count_weights: tuple[float, float, float, float] = (0.1, 0.45, 0.3, 0.15)
    min_hand_px: float = 30.0
    max_hand_fraction: float = 0.9
    focal_range: tuple[float, float] = (380.0, 1100.0)
    crop_distance_range: tuple[float, float] = (0.25, 1.0)
    forearm_probability: float = 0.9
    sleeve_probability: float = 0.5
    glove_probability: float = 0.07
    distractor_probability: float = 0.35
    shadow_probability: float = 0.35
    named_pose_fraction: float = 0.65
    degrade: DegradeConfig = field(default_factory=DegradeConfig)

    def to_dict(self) -> dict:
        """All settings as a JSON-serialisable dict."""
        return asdict(self)

    def validate(self) -> None:
        """Raise ValueError naming the setting that is out of range."""
        if self.crop_size < 16:
            raise InputError(f"crop_size must be at least 16 pixels, got {self.crop_size}")
        if min(self.frame_size) < 32:
            raise InputError(f"frame_size must be at least 32x32, got {self.frame_size}")
        if len(self.hand_count_weights) != 4 or min(self.hand_count_weights) < 0 or sum(self.hand_count_weights) <= 0:
            raise ValueError("hand_count_weights needs 4 non-negative weights (for 0..3 hands) with a positive sum")
