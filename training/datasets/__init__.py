"""Dataset loaders: every source yields training.sample.Sample objects, read lazily.

Open any of them from a spec string with ``open_dataset("rhd:/data/RHD_published_v2")``
(grammar in training/datasets/registry.py); mix several with ``open_mix([...])``.
"""

from training.datasets.base import AnnotationError, HandDataset
from training.datasets.mix import MixedDataset
from training.datasets.registry import KINDS, open_concat, open_dataset, open_mix, split_weight

__all__ = ["AnnotationError", "HandDataset", "KINDS", "MixedDataset", "open_concat", "open_dataset", "open_mix",
           "split_weight"]
