"""FastHand's own on-disk format (a folder with labels.json, see training/labels_json.py) as a lazy dataset.

Reads the data engine's output folders and ../shared/data/real_val; records are parsed
when the dataset is opened, images read on ``dataset[i]``.
"""

from __future__ import annotations

import copy
from collections import defaultdict

import numpy as np

from training.datasets.base import HandDataset
from training.labels_json import iter_records
from training.sample import Sample


class LabelsDataset(HandDataset):
    """Every record of a labels.json file (or of the folder holding it)."""

    def __init__(self, folder_or_file) -> None:
        self.records = list(iter_records(folder_or_file))
        self.name = f"labels:{folder_or_file}"

    def __len__(self) -> int:
        return len(self.records)

    def load(self, index: int) -> Sample:
        record = self.records[index]
        sample = record.load()
        sample.hands = copy.deepcopy(sample.hands)
        sample.source = sample.source or f"{self.name}/{record.image_path.name}"
        return sample


def source_origin(source: str) -> str:
    """The whole source a hand's ``source`` text names: its last ``:`` field up to the first
    ``/`` (``teacher:mediapipe:ardamavi__Sign-Language-Digits-Dataset/Dataset/0/a.jpg`` ->
    ``ardamavi__Sign-Language-Digits-Dataset``; ``""`` stays ``""``)."""
    return source.rpartition(":")[2].split("/")[0]


class SourceBalancedLabels(LabelsDataset):
    """A labels.json whose whole sources are drawn with probability proportional to
    (number of images) ** power, not to their size: power 1 is LabelsDataset's uniform
    draw, 0 gives every source the same share, 0.5 draws a source four times larger
    twice as often. Same length as the plain dataset; index i maps to a fixed record
    (a small source's records repeat, a large source's are thinned), so a MixedDataset's
    uniform draw of an index gives these shares."""

    def __init__(self, folder_or_file, power: float = 0.5) -> None:
        super().__init__(folder_or_file)
        if not 0.0 <= power <= 1.0:
            raise ValueError(f"the source-balancing power must be in [0, 1], got {power}")
        by_origin: dict[str, list[int]] = defaultdict(list)
        for index, record in enumerate(self.records):
            by_origin[source_origin(record.source)].append(index)
        sizes = np.array([len(indices) for indices in by_origin.values()], dtype=np.float64)
        shares = sizes ** power / (sizes ** power).sum()
        slots = np.maximum(1, np.round(shares * len(self.records)).astype(int))
        self.order = np.concatenate([np.resize(np.array(indices), count)
                                     for indices, count in zip(by_origin.values(), slots)])
        self.shares = {origin: float(share) for origin, share in zip(by_origin, shares)}
        self.name = f"labels-by-source:{folder_or_file}:{power:g}"

    def __len__(self) -> int:
        return len(self.order)

    def load(self, index: int) -> Sample:
        return super().load(int(self.order[index]))
