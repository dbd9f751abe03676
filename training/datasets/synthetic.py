"""The synthetic data engine (training/synth/) as a dataset: samples rendered on the fly.

Sample i is rendered with a generator seeded by (seed, i), so the same spec always yields
the same images, in any read order and in any DataLoader worker. ``crops`` are 256x256
landmark crops framed like the runtime frames a detected hand; ``frames`` are full
640x480 frames with 0-3 hands (for the detector).
"""

from __future__ import annotations

import numpy as np

from training.datasets.base import HandDataset
from training.sample import Sample
from training.synth.config import SynthConfig
from training.synth.crops import render_crop
from training.synth.frames import render_frame

RENDERERS = {"crops": render_crop, "frames": render_frame}


class SyntheticDataset(HandDataset):
    """``count`` synthetic samples of one kind ("crops" or "frames")."""

    def __init__(self, kind: str, count: int, seed: int = 0, config: SynthConfig | None = None) -> None:
        if kind not in RENDERERS:
            raise ValueError(f"synthetic kind must be one of {tuple(RENDERERS)}, got {kind!r}")
        self.kind, self.count, self.seed = kind, int(count), int(seed)
        self.config = config or SynthConfig()
        self.name = f"synth-{kind}:{count}:{seed}"

    def __len__(self) -> int:
        return self.count

    def load(self, index: int) -> Sample:
        sample = RENDERERS[self.kind](np.random.default_rng([self.seed, index]), self.config)
        sample.source = f"{self.name}/{index}:{sample.source}"
        return sample
