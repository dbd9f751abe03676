"""Several datasets as one: mixed with weights (training), or one after another (validation).


Sample i of a MixedDataset is drawn with a generator seeded by (seed, i): the source with
probability weight / sum(weights), then one of its samples uniformly. The same seed and
index always give the same sample, whatever the order in which samples are read (so it
works with several DataLoader workers).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from training.datasets.base import HandDataset
from training.sample import Sample


class MixedDataset(HandDataset):
    """``length`` samples drawn from ``sources`` by ``weights`` (default length: all sources' total)."""

    def __init__(self, sources: Sequence[HandDataset], weights: Sequence[float] | None = None,
                 length: int | None = None, seed: int = 0) -> None:
        if not sources:
            raise ValueError("a mix needs at least one dataset")
        weights = np.ones(len(sources)) if weights is None else np.asarray(weights, dtype=np.float64)
        if weights.shape != (len(sources),) or (weights < 0).any() or weights.sum() <= 0:
            raise ValueError(f"need one non-negative weight per dataset with a positive sum, got {weights.tolist()}")
        for source, weight in zip(sources, weights):
            if weight > 0 and len(source) == 0:
                raise ValueError(f"dataset {source.name!r} is empty but has weight {weight}")
        self.sources = list(sources)
        self.probabilities = weights / weights.sum()
        self.length = sum(len(s) for s in sources) if length is None else int(length)
        self.seed = seed
        self.name = "mix(" + ", ".join(f"{s.name}@{p:.3g}" for s, p in zip(sources, self.probabilities)) + ")"

    def __len__(self) -> int:
        return self.length

    def pick(self, index: int) -> tuple[int, int]:
        """(source number, index in that source) of mixed sample ``index``."""
        rng = np.random.default_rng([self.seed, index])
        source = int(rng.choice(len(self.sources), p=self.probabilities))
        return source, int(rng.integers(len(self.sources[source])))

    def load(self, index: int) -> Sample:
        source, inner = self.pick(index)
        return self.sources[source][inner]


class ConcatDataset(HandDataset):
    """Every sample of ``sources``, each exactly once: the first source's, then the next's."""

    def __init__(self, sources: Sequence[HandDataset]) -> None:
        if not sources:
            raise ValueError("a concatenation needs at least one dataset")
        self.sources = list(sources)
        self.starts = np.cumsum([0] + [len(s) for s in self.sources])
        self.name = "concat(" + ", ".join(s.name for s in self.sources) + ")"

    def __len__(self) -> int:
        return int(self.starts[-1])

    def load(self, index: int) -> Sample:
        source = int(np.searchsorted(self.starts, index, side="right")) - 1
        return self.sources[source][index - int(self.starts[source])]
