"""Opening the training and validation sources of a run from its --data specs."""

from __future__ import annotations

from training.train_config import TrainConfig
from training.datasets import open_concat, open_mix
from training.loops.examples import DataError, SourceSlice


def open_specs(specs: list[str], seed: int, what: str, whole: bool = False):
    """One source from dataset specs: mixed by weight (training.datasets.open_mix), or with
    ``whole`` every sample of each once (open_concat, for validation); DataError when a
    spec is unknown or malformed, its files are missing, or the data is empty."""
    try:
        source = open_concat(specs) if whole else open_mix(specs, seed=seed)
    except (ValueError, FileNotFoundError, OSError) as err:
        raise DataError(f"{what}: {err}") from None
    if len(source) == 0:
        raise DataError(f"{what}: {', '.join(specs)} holds no samples; check the path and split")
    return source


def split_sources(config: TrainConfig, train_source=None, val_source=None):
    """(training source, validation source) of a run.

    Sources given as arguments are used as they are; otherwise they are opened from
    config.data and config.val_data. Without validation data the last config.val_size
    items of the training source are held out (and not trained on). With
    config.val_size 0 there is no validation (None).
    """
    if config.val_size == 0:
        val_source = None
        if train_source is None:
            train_source = open_specs(config.data, config.seed, "--data")
        return train_source, None
    if train_source is None:
        train_source = open_specs(config.data, config.seed, "--data")
    if len(train_source) == 0:
        raise DataError("--data: the training dataset is empty")
    if val_source is None and config.val_data:
        val_source = open_specs(config.val_data, config.seed + 1, "--val-data", whole=True)
    if val_source is None:
        n = len(train_source)
        if n <= config.val_size:
            raise DataError(f"--data has {n} samples, not more than --val-size {config.val_size} "
                            "held out for validation; lower --val-size or pass --val-data")
        val_source = SourceSlice(train_source, n - config.val_size, n)
        train_source = SourceSlice(train_source, 0, n - config.val_size)
    if config.val_size and len(val_source) > config.val_size:
        val_source = SourceSlice(val_source, 0, config.val_size)
    return train_source, val_source
