"""FastHand's own on-disk format (a folder with labels.json, see training/labels_json.py) as a lazy dataset.

Reads the data engine's output folders and ../shared/data/real_val; records are parsed
when the dataset is opened, images read on ``dataset[i]``.
"""

from __future__ import annotations

import copy
from collections import defaultdict

import numpy as np

from training.datasets.base import HandDataset
from training.hand_view import BACK, image_view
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
    twice as often. balance_views: within each source, images showing the back of a hand
    and the others (training/hand_view.py image_view) take equal halves of its share, where
    the source has both. Same length as the plain dataset; index i maps to a fixed record
    (a small group's records repeat, a large group's are thinned) in a fixed shuffled order,
    so a MixedDataset's uniform draw of an index, and any first N indices (the --limit of
    evaluation and hand_heads), give these shares. shares: source -> its share; back_share: the
    share of the back-of-hand group (0 unless balance_views)."""

    def __init__(self, folder_or_file, power: float = 0.5, balance_views: bool = False) -> None:
        super().__init__(folder_or_file)
        if not 0.0 <= power <= 1.0:
            raise ValueError(f"the source-balancing power must be in [0, 1], got {power}")
        by_origin: dict[str, dict[bool, list[int]]] = defaultdict(lambda: defaultdict(list))
        for index, record in enumerate(self.records):
            back = balance_views and image_view(record.hands) == BACK
            by_origin[source_origin(record.source)][back].append(index)
        sizes = np.array([sum(map(len, views.values())) for views in by_origin.values()], dtype=np.float64)
        shares = sizes ** power / (sizes ** power).sum()
        groups = [(back, indices, share / len(views)) for views, share in zip(by_origin.values(), shares)
                  for back, indices in views.items()]
        slots = [max(1, round(share * len(self.records))) for _, _, share in groups]
        grouped = np.concatenate([np.resize(np.array(indices), count) for (_, indices, _), count in zip(groups, slots)])
        self.order = grouped[np.random.default_rng(0).permutation(len(grouped))]
        self.shares = {origin: float(share) for origin, share in zip(by_origin, shares)}
        self.back_share = float(sum(share for back, _, share in groups if back))
        self.name = f"labels-by-source:{folder_or_file}:{power:g}" + (":views" if balance_views else "")

    def __len__(self) -> int:
        return len(self.order)

    def load(self, index: int) -> Sample:
        return super().load(int(self.order[index]))
