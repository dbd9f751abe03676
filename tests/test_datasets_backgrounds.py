"""Hand-free photos as detector negatives, with a fixed train/test split shared by compositing."""

import cv2
import numpy as np
import pytest

from training.datasets import open_dataset
from training.datasets.backgrounds import background_files, split_of


@pytest.fixture
def photo_folder(tmp_path):
    rng = np.random.default_rng(0)
    for k in range(200):
        sub = tmp_path / f"group{k % 3}"
        sub.mkdir(exist_ok=True)
        cv2.imwrite(str(sub / f"photo{k}.jpg"), rng.integers(0, 255, (24, 32, 3), dtype=np.uint8))
    (tmp_path / "notes.txt").write_text("not an image")
    return tmp_path


def test_splits_partition_the_folder_by_path(photo_folder):
    splits = {name: background_files(photo_folder, name) for name in ("train", "val", "test")}
    assert sum(len(files) for files in splits.values()) == 200
    assert len(set().union(*map(set, splits.values()))) == 200
    for name, files in splits.items():
        assert all(split_of(p.relative_to(photo_folder).as_posix()) == name for p in files)
    assert len(splits["train"]) > len(splits["val"]) + len(splits["test"])


def test_background_samples_have_no_hands(photo_folder):
    dataset = open_dataset(f"backgrounds:{photo_folder}:all")
    assert len(dataset) == 200
    sample = dataset[3]
    assert sample.hands == [] and sample.image.shape == (24, 32, 3)


def test_bad_folder_or_split_says_what_is_wrong(photo_folder, tmp_path):
    with pytest.raises(ValueError, match="split must be one of"):
        open_dataset(f"backgrounds:{photo_folder}:validation")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        open_dataset(f"backgrounds:{tmp_path / 'missing'}")


def test_synthetic_frames_composite_onto_the_train_split(photo_folder):
    dataset = open_dataset(f"synth-frames:2:1:{photo_folder}")
    assert dataset.background_files == background_files(photo_folder, "train")
    assert dataset[0].image.shape == (480, 640, 3)
    plain = open_dataset("synth-frames:2:1")
    assert plain.background_files is None
