"""Contact sheets of what a network really trains on: the augmented inputs of a training
command, with their labels drawn.

    python -m training.sheets detector --data ... --sheet out/train_detector.png
    python -m training.campaign --sheets out/   # both networks, the campaign's mix

Takes the options of ``python -m training.train`` (the same data mix and augmentation)
plus --sheet and --count. Landmark crops show the 21 target keypoints (hollow rings:
not visible); detector inputs show hand boxes in green and ignore regions (cut hands) in
red.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

from runtime.errors import InputError, OutputError, interruptible_imports, run_cli

with interruptible_imports(__name__):
    import cv2
    import numpy as np
    import torch

    from models.conventions import HEATMAP_SIZE, INPUT_SIZE
    from runtime.crop_framing import heatmap_to_crop
    from training.train_config import ConfigError, TrainConfig, parse_config
    from training.datasets.base import keypoint_box
    from training.loops.data_specs import split_sources
    from training.loops.tasks import make_task
    from training.train import initial_weights
    from training.sample import HandAnnotation, Sample
    from training.synth.sheet import contact_sheet, draw_sample

HAND_COLOUR = (0, 255, 0)
IGNORE_COLOUR = (0, 0, 255)


def _bgr(item: dict) -> np.ndarray:
    """(3, H, W) uint8 RGB tensor of a training item -> (H, W, 3) uint8 BGR array."""
    return np.ascontiguousarray(item["image"].numpy().transpose(1, 2, 0)[..., ::-1])


def landmark_tile(item: dict) -> np.ndarray:
    """A landmark training item drawn: the crop with its target keypoints (H, W, 3 uint8 BGR)."""
    keypoints = heatmap_to_crop(item["keypoints"].numpy().astype(np.float64), INPUT_SIZE, HEATMAP_SIZE)
    visible = item["visible"].numpy()
    hand = HandAnnotation(keypoints, visible, keypoint_box(keypoints, visible))
    return draw_sample(Sample(_bgr(item), [hand]))


def detector_tile(item: dict) -> np.ndarray:
    """A detector training item drawn: the input with hand boxes and ignore regions (H, W, 3 uint8 BGR)."""
    image = _bgr(item)
    side = image.shape[0]
    for key, colour in (("boxes", HAND_COLOUR), ("ignore", IGNORE_COLOUR)):
        for x1, y1, x2, y2 in (item[key].numpy() * side).round().astype(int):
            cv2.rectangle(image, (x1, y1), (x2, y2), colour, 2)
    return image


def training_sheet(config: TrainConfig, count: int = 24, seed: int = 0) -> np.ndarray:
    """Grid (uint8 BGR) of ``count`` augmented training items of the run ``config``
    describes, drawn at random draws (seeded by ``seed``); a run from --init-weights
    takes their architecture, as training does (hand heads decide its crops)."""
    if config.init_weights:
        config = replace(config, arch=initial_weights(config).arch)
    task = make_task(config, torch.device("cpu"))
    train_source, _ = split_sources(replace(config, val_size=0))
    dataset = task.train_dataset(train_source)
    draws = np.random.default_rng(seed).integers(0, len(dataset), size=count)
    draw = landmark_tile if config.task == "landmarks" else detector_tile
    tiles = [Sample(draw(dataset[int(d)])) for d in draws]
    return contact_sheet(tiles, columns=6, tile=INPUT_SIZE, annotate=False)


def write_sheet(config: TrainConfig, path: Path, count: int = 24) -> Path:
    """Write training_sheet(config) as a PNG file at path (folders made); returns path."""
    if path.suffix.lower() != ".png":
        raise InputError(f"--sheet must name a .png file, got {path}")
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), training_sheet(config, count)):
        raise OutputError(f"could not write {path}")
    return path


@run_cli
def main(argv: list[str] | None = None) -> int:
    own = argparse.ArgumentParser(prog="python -m training.sheets", add_help=False,
                                  description="A contact sheet of what a training run trains on: its augmented "
                                              "inputs with their labels drawn.",
                                  epilog="Every other option is an option of python -m training.train (see its "
                                         "--help): the sheet shows that run's training inputs.")
    own.add_argument("--sheet", type=Path, required=True, help="PNG file to write")
    own.add_argument("--count", type=int, default=24, help="training items on the sheet")
    argv = sys.argv[1:] if argv is None else list(argv)
    if "-h" in argv or "--help" in argv:
        own.print_help()
        return 0
    args, training_argv = own.parse_known_args(argv)
    config = parse_config(training_argv)
    if args.count < 1:
        raise ConfigError("--count must be at least 1")
    print(f"wrote {write_sheet(config, args.sheet, args.count)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
