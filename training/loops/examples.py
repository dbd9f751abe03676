"""torch Datasets that turn Samples of any source into network inputs and labels.

A *source* is anything with ``len(source)`` and ``source[i] -> training.sample.Sample``
(dataset loaders, the synthetic engine, mixes). Items are indexed by *draws*
(training/loops/sampler.py): draw d reads ``source[d % len(source)]`` and, when
augmenting, seeds its randomness with (seed, d).
"""

from __future__ import annotations

import numpy as np
import torch
from torch.utils.data import Dataset

from models.conventions import HEATMAP_SIZE
from runtime.errors import InputError
from runtime.crop_framing import crop_to_heatmap, invert_affine
from runtime.hand_side import palm_facing_side
from training.augment import CROP_SIZE, detector_example, handless_example, landmark_example, mosaic_example
from training.negative_crops import background_window, slid_off
from training.train_config import CropAugment, FrameAugment
from training.sample import Sample, whole_hands

MAX_HANDLESS_SKIP = 32
"""A landmark item whose sample has no hand inside its image (training/sample.py whole_hands)
moves on to the next sample, this many times at most."""


class DataError(InputError, ValueError):
    """A data source cannot be used for training; the message says why."""


class SourceSlice:
    """Items start .. stop - 1 of a source, as a source of their own."""

    def __init__(self, source, start: int, stop: int) -> None:
        self.source, self.start, self.stop = source, start, stop

    def __len__(self) -> int:
        return self.stop - self.start

    def __getitem__(self, index: int) -> Sample:
        if not 0 <= index < len(self):
            raise IndexError(f"index {index} out of range for {len(self)} items")
        return self.source[self.start + index]


def _draw_rng(seed: int, draw: int, augment: bool) -> np.random.Generator | None:
    return np.random.default_rng([seed, draw]) if augment else None


def _image_tensor(image: np.ndarray) -> torch.Tensor:
    """(H, W, 3) uint8 RGB -> (3, H, W) uint8 tensor."""
    return torch.from_numpy(np.ascontiguousarray(image.transpose(2, 0, 1)))


class _Examples(Dataset):
    """Items of a non-empty source; ``augment`` (a CropAugment or FrameAugment, None for
    the runtime's plain view) and ``seed`` drive each draw's randomness."""

    def __init__(self, source, seed: int = 0, augment: CropAugment | FrameAugment | None = None) -> None:
        if len(source) == 0:
            raise DataError("the dataset is empty: it has no samples to train or validate on")
        self.source, self.seed, self.augment = source, seed, augment

    def __len__(self) -> int:
        return len(self.source)


class LandmarkExamples(_Examples):
    """Landmark crops: item -> dict of

    image (3, 256, 256) uint8 RGB; keypoints (21, 2) float32 heatmap pixels; visible
    (21,) bool; crop_to_frame (2, 3) float64 matrix from crop to source-image pixels;
    frame_keypoints (21, 2) float32 and box (4,) float32 of the hand in source pixels;
    presence () float32, 1 for a crop of a hand and 0 for one without; right () int64,
    1 for a right hand as the crop shows it, 0 for a left one, -1 unknown or no hand.

    negative_share (only when augmenting): the share of draws that become crops without a
    hand (training/negative_crops.py): a box slid off the drawn hand (where one fits, else
    the hand) or, for a sample without hands, a window of it. With negative_share 0 samples
    without hands are skipped.
    """

    def __init__(self, source, seed: int = 0, augment: CropAugment | None = None,
                 negative_share: float = 0.0) -> None:
        super().__init__(source, seed, augment)
        self.negative_share = negative_share if augment is not None else 0.0

    def __getitem__(self, draw: int) -> dict:
        rng = _draw_rng(self.seed, draw, self.augment is not None)
        augment = self.augment or CropAugment()
        n = len(self.source)
        for skip in range(MAX_HANDLESS_SKIP):
            sample = self.source[(draw + skip) % n]
            whole = whole_hands(sample)
            if whole:
                break
            if self.negative_share > 0 and not sample.hands:
                height, width = sample.image.shape[:2]
                return handless_item(sample.image, background_window((width, height), rng), rng, augment)
        else:
            raise DataError(f"{MAX_HANDLESS_SKIP} consecutive samples from index {draw % n} have "
                            "no labelled hand inside the image: the landmark network needs hands "
                            "(use a crops or annotated source)")
        hand = whole[int(rng.integers(len(whole))) if rng is not None else 0]
        if self.negative_share > 0 and rng.random() < self.negative_share:
            height, width = sample.image.shape[:2]
            boxes = np.array([h.box for h in sample.hands], np.float32)
            box = slid_off(hand.box, (width, height), boxes, rng)
            if box is not None:
                return handless_item(sample.image, box, rng, augment)
        example = landmark_example(sample.image, hand, rng, augment)
        return {
            "image": _image_tensor(example.image),
            "keypoints": torch.from_numpy(crop_to_heatmap(example.keypoints, CROP_SIZE,
                                                          HEATMAP_SIZE).astype(np.float32)),
            "visible": torch.from_numpy(example.visible),
            "crop_to_frame": torch.from_numpy(invert_affine(example.matrix)),
            "frame_keypoints": torch.from_numpy(hand.keypoints.copy()),
            "box": torch.from_numpy(hand.box.copy()),
            "presence": torch.tensor(1.0),
            "right": torch.tensor(RIGHT_LABELS[example.handedness]),
            "back": torch.tensor(back_label(example.keypoints, example.handedness)),
        }


RIGHT_LABELS = {"right": 1, "left": 0, "unknown": -1}
"""A crop's handedness -> its ``right`` label."""


def back_label(keypoints: np.ndarray, handedness: str) -> int:
    """The ``back`` label of a crop's hand: 1 when the camera sees its back, 0 its palm (from
    its (21, 2) landmarks' layout and its handedness), -1 when its side is unknown."""
    right = RIGHT_LABELS[handedness]
    return -1 if right < 0 else int(palm_facing_side(keypoints) != right)


def handless_item(image: np.ndarray, box: np.ndarray, rng: np.random.Generator, augment: CropAugment) -> dict:
    """The item of a crop of box (4,) without a hand: every keypoint invisible, presence 0."""
    example = handless_example(image, box, rng, augment)
    zeros = torch.zeros((len(example.visible), 2), dtype=torch.float32)
    return {"image": _image_tensor(example.image), "keypoints": zeros,
            "visible": torch.from_numpy(example.visible),
            "crop_to_frame": torch.from_numpy(invert_affine(example.matrix)),
            "frame_keypoints": zeros.clone(), "box": torch.from_numpy(box.copy()),
            "presence": torch.tensor(0.0), "right": torch.tensor(-1), "back": torch.tensor(-1)}


class DetectorExamples(_Examples):
    """Letterboxed frames: item -> dict of image (3, 256, 256) uint8 RGB, boxes (K, 4)
    float32 normalised x1, y1, x2, y2 of the input, ignore (M, 4) float32 regions of cut
    hands in the same units, frame_boxes (G, 4) float32 all hand boxes in source pixels
    and frame_size (2,) int64 source width, height.

    When augmenting, with probability augment.mosaic_prob the input is a mosaic of this
    draw's sample and three more drawn at random (frame_boxes and frame_size stay the
    first sample's: validation never augments)."""

    def __getitem__(self, draw: int) -> dict:
        rng = _draw_rng(self.seed, draw, self.augment is not None)
        augment = self.augment or FrameAugment()
        sample = self.source[draw % len(self.source)]
        example = detector_example(sample, rng, augment)
        if rng is not None and rng.random() < augment.mosaic_prob:
            others = [self.source[int(i)] for i in rng.integers(len(self.source), size=3)]
            example = mosaic_example([example] + [detector_example(s, rng, augment) for s in others])
        frame_boxes = np.array([hand.box for hand in sample.hands], np.float32).reshape(-1, 4)
        height, width = sample.image.shape[:2]
        return {"image": _image_tensor(example.image), "boxes": torch.from_numpy(example.boxes),
                "ignore": torch.from_numpy(example.ignore),
                "frame_boxes": torch.from_numpy(frame_boxes),
                "frame_size": torch.tensor([width, height])}


def collate_detector(items: list[dict]) -> dict:
    """Stack images to (B, 3, 256, 256) uint8 and frame sizes to (B, 2); boxes, ignore
    and frame_boxes stay lists of B (K_b, 4) tensors."""
    return {"image": torch.stack([item["image"] for item in items]),
            "frame_size": torch.stack([item["frame_size"] for item in items]),
            "boxes": [item["boxes"] for item in items],
            "ignore": [item["ignore"] for item in items],
            "frame_boxes": [item["frame_boxes"] for item in items]}
