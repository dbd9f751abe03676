"""SynthSource: an indexable, deterministic source of synthetic Samples (numpy/OpenCV only)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from training.sample import Sample
from training.synth.backgrounds import image_files
from training.synth.synth_config import SynthConfig
from training.synth.crops import render_crop
from training.synth.frames import render_frame

KINDS = ("crops", "frames")


class SynthSource:
    """Synthetic samples on the fly: ``source[i]`` is the same Sample for the same (seed, i).

    kind: "crops" (config.crop_size square landmark crops, one hand, framed like the
    runtime frames a detection) or "frames" (config.frame_size frames with 0-3 hands).
    length: len() of the source. background_dir: optional folder of images whose crops
    serve as backgrounds (searched recursively).
    """

    def __init__(self, kind: str = "crops", seed: int = 0, length: int = 10000,
                 config: SynthConfig | None = None, background_dir: str | Path | None = None) -> None:
        if kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
        if length < 0:
            raise ValueError(f"length must be >= 0, got {length}")
        if seed < 0:
            raise ValueError(f"seed must be >= 0, got {seed}")
        self.kind, self.seed, self.length = kind, int(seed), int(length)
        self.config = config or SynthConfig()
        self.config.validate()
        self.background_files = image_files(background_dir) if background_dir is not None else None
        self._render = render_crop if kind == "crops" else render_frame

    def __len__(self) -> int:
        return self.length

    def __getitem__(self, index: int) -> Sample:
        if not -self.length <= index < self.length:
            raise IndexError(f"index {index} out of range for a SynthSource of length {self.length}")
        index %= self.length
        rng = np.random.default_rng([self.seed, index])
        return self._render(rng, self.config, self.background_files)
