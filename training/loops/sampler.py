"""Which items every process trains on, epoch by epoch, reproducibly.

A *draw* is an integer that names one training item of one epoch: epoch e uses the
draws e * epoch_size ... (e + 1) * epoch_size - 1, shuffled. The data view turns a draw
into a source index (draw modulo the source length) and seeds that item's augmentation
with the draw, so the items of a run depend only on the seed, never on the number of
DataLoader workers or on where a run was resumed.
"""

from __future__ import annotations

import torch
from torch.utils.data import Sampler


class EpochSampler(Sampler[int]):
    """Shuffled draws of one epoch for one process of a (possibly distributed) run.

    epoch_size: draws per epoch (all processes together). batch_size: items per step
    and process. The epoch is cut to a whole number of global steps
    (``steps_per_epoch``); process ``rank`` takes every ``world_size``-th draw of the
    shuffled order, so the processes' batches are disjoint. ``set_epoch`` picks the
    epoch, ``skip_batches`` starts the next iteration that many steps into it (resume).
    """

    def __init__(self, epoch_size: int, batch_size: int, seed: int, rank: int = 0,
                 world_size: int = 1, shuffle: bool = True) -> None:
        self.epoch_size = epoch_size
        self.batch_size = batch_size
        self.seed = seed
        self.rank = rank
        self.world_size = world_size
        self.shuffle = shuffle
        self.epoch = 0
        self.skip = 0
        self.steps_per_epoch = epoch_size // (batch_size * world_size)

    def set_epoch(self, epoch: int, skip_batches: int = 0) -> None:
        """Iterate over epoch ``epoch``, starting ``skip_batches`` steps in."""
        self.epoch = epoch
        self.skip = skip_batches

    def draws(self) -> torch.Tensor:
        """This process's draws of the current epoch, in order, skipped steps removed:
        a 1-D int64 tensor of draw numbers (see the module docstring)."""
        if self.shuffle:
            generator = torch.Generator().manual_seed(self.seed * 1_000_003 + self.epoch)
            order = torch.randperm(self.epoch_size, generator=generator)
        else:
            order = torch.arange(self.epoch_size)
        used = order[: self.steps_per_epoch * self.batch_size * self.world_size]
        mine = used[self.rank:: self.world_size]
        return mine[self.skip * self.batch_size:] + self.epoch * self.epoch_size

    def __iter__(self):
        return iter(self.draws().tolist())

    def __len__(self) -> int:
        return (self.steps_per_epoch - self.skip) * self.batch_size
