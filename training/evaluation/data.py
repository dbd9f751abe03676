"""The labelled data of an evaluation: dataset specs (training/datasets/registry.py) opened,
limited and read sample by sample, with errors that name the spec."""

from __future__ import annotations

import argparse
from collections.abc import Iterator
from dataclasses import dataclass

from training.datasets import KINDS, open_dataset
from training.datasets.base import HandDataset
from runtime.errors import InputError
from training.sample import Sample


@dataclass(frozen=True)
class EvalData:
    """One opened dataset: its spec, the dataset, and how many of its first samples to read."""

    spec: str
    dataset: HandDataset
    count: int


def open_data(specs: list[str], limit: int) -> list[EvalData]:
    """The datasets of the specs, each limited to its first ``limit`` samples (0 = all);
    InputError for unknown, missing or empty data."""
    if not specs:
        raise InputError("no dataset given: pass --data SPEC (e.g. labels:../shared/data/real_val)")
    opened = []
    for spec in specs:
        try:
            dataset = open_dataset(spec)
        except (ValueError, OSError) as exc:
            raise InputError(f"--data {spec}: {exc}") from None
        if len(dataset) == 0:
            raise InputError(f"--data {spec}: the dataset holds no samples; check the path and split")
        opened.append(EvalData(spec, dataset, min(len(dataset), limit) if limit else len(dataset)))
    return opened


def read_samples(data: EvalData) -> Iterator[Sample]:
    """Samples 0 .. data.count - 1; InputError naming the spec and the index when one cannot be read."""
    for i in range(data.count):
        try:
            sample = data.dataset[i]
        except (ValueError, OSError) as exc:
            raise InputError(f"--data {data.spec}: sample {i}: {exc}") from None
        yield sample


def data_entries(datasets: list[EvalData]) -> list[dict]:
    """What a report says about its data: [{"spec", "samples", "dataset_size"}]."""
    return [{"spec": d.spec, "samples": d.count, "dataset_size": len(d.dataset)} for d in datasets]


def spec_parser(prog: str, description: str) -> argparse.ArgumentParser:
    """An ArgumentParser whose help ends with the dataset spec grammar (for --data)."""
    return argparse.ArgumentParser(prog=prog, description=description,
                                   formatter_class=argparse.RawDescriptionHelpFormatter,
                                   epilog="dataset specs (training/datasets/registry.py):\n  "
                                   + "\n  ".join(usage for _, usage in KINDS.values()))
