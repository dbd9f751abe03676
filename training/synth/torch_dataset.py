"""SynthTorchDataset: the data engine as an on-the-fly PyTorch Dataset (training side only).

Each item is a dict of tensors:

kind "crops" (one hand per item):
    image      float32 (3, H, W) RGB in [0, 1]
    keypoints  float32 (21, 2) x, y in image pixels (pixel-centre convention)
    visible    float32 (21,) 1 visible, 0 occluded or outside
    box        float32 (4,) x1, y1, x2, y2 tight hand box, pixels
    keypoints_3d float32 (21, 3) camera coordinates, metres
    handedness int64 () 0 left, 1 right

kind "frames" (up to max_hands hands, padded):
    image      float32 (3, H, W) RGB in [0, 1]
    keypoints  float32 (max_hands, 21, 2); visible float32 (max_hands, 21)
    boxes      float32 (max_hands, 4); keypoints_3d float32 (max_hands, 21, 3)
    handedness int64 (max_hands,); hand_mask bool (max_hands,) True for real hands
    num_hands  int64 ()

Items are deterministic per (seed, index), whatever the DataLoader worker.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from torch.utils.data import Dataset

from training.sample import Sample
from training.synth.synth_config import SynthConfig
from training.synth.source import SynthSource


def image_tensor(image_bgr: np.ndarray) -> torch.Tensor:
    """(H, W, 3) uint8 BGR -> (3, H, W) float32 RGB in [0, 1]."""
    rgb = np.ascontiguousarray(image_bgr[:, :, ::-1].transpose(2, 0, 1))
    return torch.from_numpy(rgb).float().div_(255.0)


class SynthTorchDataset(Dataset):
    """Synthetic crops or frames rendered on the fly (see the module docstring for items)."""

    def __init__(self, kind: str = "crops", seed: int = 0, length: int = 10000, config: SynthConfig | None = None,
                 background_dir: str | Path | None = None, max_hands: int = 3) -> None:
        self.source = SynthSource(kind, seed, length, config, background_dir)
        self.kind = kind
        self.max_hands = max_hands

    def __len__(self) -> int:
        return len(self.source)

    def __getitem__(self, index: int) -> dict[str, torch.Tensor]:
        sample = self.source[index]
        if self.kind == "crops":
            return self._crop_item(sample)
        return self._frame_item(sample)

    @staticmethod
    def _crop_item(sample: Sample) -> dict[str, torch.Tensor]:
        hand = sample.hands[0]
        return {
            "image": image_tensor(sample.image),
            "keypoints": torch.from_numpy(hand.keypoints.astype(np.float32)),
            "visible": torch.from_numpy(hand.visible.astype(np.float32)),
            "box": torch.from_numpy(hand.box.astype(np.float32)),
            "keypoints_3d": torch.from_numpy(hand.keypoints_3d.astype(np.float32)),
            "handedness": torch.tensor(1 if hand.handedness == "right" else 0, dtype=torch.int64),
        }

    def _frame_item(self, sample: Sample) -> dict[str, torch.Tensor]:
        max_hands = self.max_hands
        keypoints = np.zeros((max_hands, 21, 2), np.float32)
        visible = np.zeros((max_hands, 21), np.float32)
        boxes = np.zeros((max_hands, 4), np.float32)
        keypoints_3d = np.zeros((max_hands, 21, 3), np.float32)
        side = np.zeros(max_hands, np.int64)
        hands = sample.hands[:max_hands]
        for i, hand in enumerate(hands):
            keypoints[i], visible[i], boxes[i], keypoints_3d[i] = (hand.keypoints, hand.visible, hand.box,
                                                                   hand.keypoints_3d)
            side[i] = 1 if hand.handedness == "right" else 0
        mask = np.arange(max_hands) < len(hands)
        return {
            "image": image_tensor(sample.image),
            "keypoints": torch.from_numpy(keypoints), "visible": torch.from_numpy(visible),
            "boxes": torch.from_numpy(boxes), "keypoints_3d": torch.from_numpy(keypoints_3d),
            "handedness": torch.from_numpy(side), "hand_mask": torch.from_numpy(mask),
            "num_hands": torch.tensor(len(hands), dtype=torch.int64),
        }
