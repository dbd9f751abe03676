"""FastHand's own on-disk format (a folder with labels.json, see training/labels_json.py) as a lazy dataset.

Reads the data engine's output folders and ../shared/data/real_val; records are parsed
when the dataset is opened, images read on ``dataset[i]``.
"""

from __future__ import annotations

import copy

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
