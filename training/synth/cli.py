"""Command line of the data engine:

    python -m training.synth --kind crops|frames|sequence --count N --seed S --out DIR
                             [--sheet FILE.png] [--background-dir DIR] [--size WxH]

Writes a dataset folder (images/, labels.json, info.json; see training/labels_json.py)
and optionally a contact sheet of the first images. Exit code 2 for bad arguments.
"""

from __future__ import annotations

import argparse
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import cv2

from runtime.errors import OutputError, run_cli
from runtime.output_paths import check_outputs
from training.synth.synth_config import SynthConfig
from training.synth.sequence import render_sequence
from training.synth.sheet import contact_sheet
from training.synth.source import SynthSource
from training.synth.writer import IMAGE_FORMATS, prepare_folder, write_dataset

SHEET_MAX = 36
"""At most this many images go on a contact sheet."""


def _size(text: str) -> tuple[int, int]:
    try:
        width, height = (int(part) for part in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must look like 640x480, got {text!r}") from None
    if width < 32 or height < 32:
        raise argparse.ArgumentTypeError(f"size must be at least 32x32, got {text!r}")
    return width, height


def build_parser() -> argparse.ArgumentParser:
    """The argparse parser of the CLI."""
    parser = argparse.ArgumentParser(prog="python -m training.synth", description="Render a synthetic hand dataset.")
    parser.add_argument("--kind", choices=("crops", "frames", "sequence"), required=True,
                        help="crops: 256x256 landmark crops; frames: full frames with 0-3 hands; "
                             "sequence: one moving hand")
    parser.add_argument("--count", type=int, required=True, help="number of images (frames, for a sequence)")
    parser.add_argument("--seed", type=int, default=0, help="random seed; the same seed gives the same data")
    parser.add_argument("--out", type=Path, required=True, help="output dataset folder (created)")
    parser.add_argument("--sheet", type=Path, help="also write a contact sheet PNG of the first images")
    parser.add_argument("--background-dir", type=Path, help="folder of images to crop backgrounds from (optional)")
    parser.add_argument("--size", type=_size, help="frame size WxH for frames and sequences (default 640x480)")
    parser.add_argument("--crop-size", type=int, default=256, help="side of landmark crops in pixels")
    parser.add_argument("--hands", type=int, default=1, choices=(1, 2), help="hands in a sequence")
    parser.add_argument("--image-format", choices=IMAGE_FORMATS, default="jpg", help="image file format")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    return parser


def _samples(args, config: SynthConfig) -> Iterator:
    if args.kind == "sequence":
        return render_sequence(args.count, seed=args.seed, size=config.frame_size, num_hands=args.hands, config=config)
    source = SynthSource(args.kind, args.seed, args.count, config, args.background_dir)
    return (source[i] for i in range(len(source)))


@run_cli
def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 ok, 2 bad input)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.count < 0:
        parser.error(f"--count must be 0 or more, got {args.count}")
    if args.seed < 0:
        parser.error(f"--seed must be 0 or more, got {args.seed}")
    if args.crop_size < 16:
        parser.error(f"--crop-size must be at least 16, got {args.crop_size}")
    if args.sheet is not None and args.sheet.suffix.lower() != ".png":
        parser.error(f"--sheet must name a .png file, got {args.sheet}")
    if args.sheet is not None and args.count < 1:
        parser.error("--sheet needs --count of at least 1")
    config = SynthConfig(crop_size=args.crop_size)
    if args.size is not None:
        config = replace(config, frame_size=args.size)
    check_outputs({"--background-dir": args.background_dir}, {"--sheet": args.sheet},
                  output_folders={"--out": args.out})
    prepare_folder(args.out)
    if args.sheet is not None:
        try:
            args.sheet.parent.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise OutputError(f"cannot create the folder of --sheet {args.sheet} ({err.strerror or err})") from None
    samples = _samples(args, config)
    kept: list = []

    def remember(stream):
        for sample in stream:
            if args.sheet is not None and len(kept) < SHEET_MAX:
                kept.append(sample)
            yield sample

    info = {"generator": "training.synth", "kind": args.kind, "seed": args.seed, "count": args.count,
            "config": config.to_dict(), "background_dir": str(args.background_dir) if args.background_dir else None}
    labels = write_dataset(args.out, remember(samples), args.count, info, args.image_format, not args.no_progress)
    if args.sheet is not None:
        sheet = contact_sheet(kept, columns=6, tile=256 if args.kind == "crops" else 320)
        if not cv2.imwrite(str(args.sheet), sheet):
            raise OutputError(f"could not write {args.sheet}")
    print(f"wrote {args.count} images and {labels}")
    if args.sheet is not None:
        print(f"wrote contact sheet {args.sheet}")
    return 0
