"""The synthetic data engine (training/synth/) as a dataset: samples rendered on the fly.

Sample i is rendered with a generator seeded by (seed, i), so the same spec always yields
the same images, in any read order and in any DataLoader worker. ``crops`` are 256x256
landmark crops framed like the runtime frames a detected hand; ``frames`` are full
640x480 frames with 0-3 hands (for the detector). With a ``background_dir`` most
backgrounds are crops of real photos (its ``train`` split, training/datasets/backgrounds.py):
synthetic hands composited onto real rooms, fabrics and faces.
"""

from __future__ import annotations

import numpy as np

from training.datasets.backgrounds import background_files
from training.datasets.base import HandDataset
from training.sample import Sample
from training.synth.synth_config import SynthConfig
from training.synth.crops import render_crop
from training.synth.frames import render_frame

RENDERERS = {"crops": render_crop, "frames": render_frame}


class SyntheticDataset(HandDataset):
    """``count`` synthetic samples of one kind ("crops" or "frames")."""

    def __init__(self, kind: str, count: int, seed: int = 0, config: SynthConfig | None = None,
                 background_dir: str | None = None) -> None:
        if kind not in RENDERERS:
            raise ValueError(f"synthetic kind must be one of {tuple(RENDERERS)}, got {kind!r}")
        self.kind, self.count, self.seed = kind, int(count), int(seed)
        self.config = config or SynthConfig()
        self.background_files = background_files(background_dir, "train") if background_dir else None
        self.name = f"synth-{kind}:{count}:{seed}" + (f":{background_dir}" if background_dir else "")

    def __len__(self) -> int:
        return self.count

    def load(self, index: int) -> Sample:
        sample = RENDERERS[self.kind](np.random.default_rng([self.seed, index]), self.config,
                                      self.background_files)
        sample.source = f"{self.name}/{index}:{sample.source}"
        return sample
