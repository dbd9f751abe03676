"""Real photos without hands as detector negatives, and the split that keeps some apart.

``backgrounds:DIR[:train|val|test|all]`` yields every image under DIR (recursively) as a
Sample with no hands: the detector learns that rooms, faces, arms, fabrics and skin-
coloured objects are not hands. The split is fixed by each file's path below DIR (CRC-32
modulo 2 * HELD_OUT_SHARE: 0 is ``test``, HELD_OUT_SHARE is ``val``, the rest ``train``;
one file in HELD_OUT_SHARE is held out, half for each), so training, synthetic
compositing (``synth-frames:N:SEED:DIR`` and ``paste:`` use the ``train`` files), the
choice of snapshots and thresholds (``val``: false hands count against the detector's
AP) and the reported false-positive rate (``test``) never share an image.
"""

from __future__ import annotations

import zlib
from pathlib import Path

from training.datasets.base import HandDataset, read_image
from training.sample import Sample
from training.synth.backgrounds import image_files

SPLITS = ("train", "val", "test", "all")
HELD_OUT_SHARE = 10
"""One background in this many (by path hash) is held out: half as ``val``, half as ``test``."""


def split_of(relative_path: str) -> str:
    """"train", "val" or "test": the split of the background at this path (relative to its
    folder, '/' separated)."""
    bucket = zlib.crc32(relative_path.encode("utf-8")) % (2 * HELD_OUT_SHARE)
    return "test" if bucket == 0 else "val" if bucket == HELD_OUT_SHARE else "train"


def background_files(folder, split: str = "train") -> list[Path]:
    """Sorted image files under folder that belong to ``split`` ("train", "val", "test" or "all").

    Raises FileNotFoundError / ValueError naming the folder when it is missing, holds no
    images, or the split is unknown or empty.
    """
    if split not in SPLITS:
        raise ValueError(f"background split must be one of {', '.join(SPLITS)}, got {split!r}")
    root = Path(folder)
    files = image_files(root)
    if split != "all":
        files = [p for p in files if split_of(p.relative_to(root).as_posix()) == split]
    if not files:
        raise ValueError(f"background folder {root} has no images in split {split!r}")
    return files


class BackgroundDataset(HandDataset):
    """Every image of one split of a folder of hand-free photos, as Samples with no hands."""

    def __init__(self, folder, split: str = "train") -> None:
        self.files = background_files(folder, split)
        self.name = f"backgrounds:{folder}:{split}"

    def __len__(self) -> int:
        return len(self.files)

    def load(self, index: int) -> Sample:
        path = self.files[index]
        return Sample(read_image(path), [], f"{self.name}/{path.name}")
