"""Hand-free photos as detector negatives, with a fixed train/test split shared by compositing."""

import cv2
import numpy as np
import pytest

from training.datasets import open_dataset
from training.datasets.backgrounds import TEST_SHARE, background_files, in_test_split


@pytest.fixture
def photo_folder(tmp_path):
    rng = np.random.default_rng(0)
    for k in range(40):
        sub = tmp_path / f"group{k % 3}"
        sub.mkdir(exist_ok=True)
        cv2.imwrite(str(sub / f"photo{k}.jpg"), rng.integers(0, 255, (48, 64, 3), dtype=np.uint8))
    (tmp_path / "notes.txt").write_text("not an image")
    return tmp_path


def test_splits_partition_the_folder_by_path(photo_folder):
    train = background_files(photo_folder, "train")
    test = background_files(photo_folder, "test")
    assert len(train) + len(test) == 40 and not set(train) & set(test)
    assert all(in_test_split(p.relative_to(photo_folder).as_posix()) for p in test)
    assert 0 < len(test) < 40 / TEST_SHARE * 3


def test_background_samples_have_no_hands(photo_folder):
    dataset = open_dataset(f"backgrounds:{photo_folder}:all")
    assert len(dataset) == 40
    sample = dataset[3]
    assert sample.hands == [] and sample.image.shape == (48, 64, 3)


def test_bad_folder_or_split_says_what_is_wrong(photo_folder, tmp_path):
    with pytest.raises(ValueError, match="split must be one of"):
        open_dataset(f"backgrounds:{photo_folder}:val")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        open_dataset(f"backgrounds:{tmp_path / 'missing'}")


def test_synthetic_frames_composite_onto_the_train_split(photo_folder):
    dataset = open_dataset(f"synth-frames:2:1:{photo_folder}")
    assert dataset.background_files == background_files(photo_folder, "train")
    assert dataset[0].image.shape == (480, 640, 3)
    plain = open_dataset("synth-frames:2:1")
    assert plain.background_files is None
