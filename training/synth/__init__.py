"""FastHand's synthetic hand data engine (numpy + OpenCV; torch only in torch_dataset.py).

Public API:
    SynthSource(kind="crops" | "frames", seed, length, config, background_dir)[i] -> Sample
    SynthConfig: every renderer setting
    training.synth.sequence.render_sequence(num_frames, seed, size) -> Iterator[Sample]
    training.synth.torch_dataset.SynthTorchDataset: on-the-fly torch Dataset
CLI: python -m training.synth --kind crops|frames|sequence --count N --seed S --out DIR [--sheet FILE.png]
See training/synth/README.md.
"""

from training.synth.synth_config import SynthConfig
from training.synth.source import SynthSource

__all__ = ["SynthConfig", "SynthSource"]
