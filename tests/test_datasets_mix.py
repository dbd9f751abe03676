"""Weighted mixing of datasets and the spec registry."""

import numpy as np
import pytest

from training.datasets import HandDataset, MixedDataset, open_dataset, open_mix, split_weight
from training.sample import Sample


class Tagged(HandDataset):
    """n blank samples whose source says which dataset and index they are."""

    def __init__(self, tag, n):
        self.name, self.n = tag, n

    def __len__(self):
        return self.n

    def load(self, index):
        return Sample(image=np.zeros((2, 2, 3), np.uint8), source=f"{self.name}/{index}")


def test_mix_follows_weights_and_is_deterministic():
    mix = MixedDataset([Tagged("a", 5), Tagged("b", 50)], [3.0, 1.0], length=4000, seed=7)
    sources = [mix[i].source for i in range(len(mix))]
    share_a = np.mean([s.startswith("a/") for s in sources])
    assert share_a == pytest.approx(0.75, abs=0.03)
    again = MixedDataset([Tagged("a", 5), Tagged("b", 50)], [3.0, 1.0], length=4000, seed=7)
    assert [again[i].source for i in reversed(range(4000))] == sources[::-1]
    other = MixedDataset([Tagged("a", 5), Tagged("b", 50)], [3.0, 1.0], length=4000, seed=8)
    assert [other[i].source for i in range(4000)] != sources
    assert {int(s.split("/")[1]) for s in sources if s.startswith("a/")} == set(range(5))


def test_mix_rejects_bad_weights_and_empty_sources():
    with pytest.raises(ValueError, match="weight"):
        MixedDataset([Tagged("a", 1)], [-1.0])
    with pytest.raises(ValueError, match="empty"):
        MixedDataset([Tagged("a", 0), Tagged("b", 1)], [1.0, 1.0])
    assert len(MixedDataset([Tagged("a", 0), Tagged("b", 3)], [0.0, 1.0])) == 3


def test_index_bounds():
    ds = Tagged("a", 3)
    assert ds[-1].source == "a/2"
    with pytest.raises(IndexError):
        ds[3]


def test_spec_parsing_errors():
    with pytest.raises(ValueError, match="use one of"):
        open_dataset("imagenet:/data")
    with pytest.raises(ValueError, match="use one of"):
        open_dataset("rhd")
    with pytest.raises(ValueError, match=r"usage: coco:ANNOTATIONS.json:IMAGE_ROOT"):
        open_dataset("coco:/only/one/path.json")
    with pytest.raises(FileNotFoundError, match="RHD annotation pickle not found"):
        open_dataset("rhd:/nonexistent/rhd")
    with pytest.raises(ValueError, match="no dataset"):
        open_mix([])


def test_split_weight():
    assert split_weight("rhd:/a/b@0.25") == ("rhd:/a/b", 0.25)
    assert split_weight("rhd:/a/b") == ("rhd:/a/b", 1.0)
    assert split_weight("labels:/x@home/labels.json") == ("labels:/x@home/labels.json", 1.0)


def test_validation_concatenation_reads_every_sample_once_in_order():
    from training.datasets import open_concat
    from training.datasets.mix import ConcatDataset

    both = open_concat(["synth-crops:3:1", "synth-crops:2:2"])
    assert isinstance(both, ConcatDataset) and len(both) == 5
    np.testing.assert_array_equal(both[3].image, open_dataset("synth-crops:2:2")[0].image)
    np.testing.assert_array_equal(both[2].image, open_dataset("synth-crops:3:1")[2].image)
    assert open_concat(["synth-crops:3:1"]).name == "synth-crops:3:1"
    with pytest.raises(ValueError, match="without weights"):
        open_concat(["synth-crops:3:1@0.5"])
