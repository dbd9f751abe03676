"""Landmark accuracy on turned and shrunk hands, with each tracking crop.

    benchmarks/rotated_hands.py --data labels:data/distilled/val --limit 150 --json out/rotated_val.json
    benchmarks/rotated_hands.py --data labels:data/distilled/test --angles 0,45,90,135,180 --crops box,rotated
    benchmarks/rotated_hands.py --data labels:data/distilled/val --hand-sides native,48,64,96,128

Every labelled image (its first hand) is turned by each angle of --angles (degrees,
clockwise on screen, about the hand's centre, on a canvas large enough to hold the whole
image), shrunk whole for each side of --hand-sides by the factor that makes the upright
hand's landmark box that many pixels on its longer side ("native": as photographed; an image
whose hand is already smaller is left out of that side), and shown to FastHand as a still video of --frames
frames, in tracking mode, once per crop of --crops (runtime/pipeline.py TRACKING_CROPS). The
first frame is detected; the next ones follow the hand with that crop. Reported per crop,
side and angle, on the last frame: the share of hands found (a reported hand whose box holds
the true hand's centre), PCK@0.2 of the true landmarks' box on the found hands, and PCK with
misses counted wrong. The first frame is the same for every crop, so a difference comes from
tracking. Shrinking shows what a hand seen from afar gives the crop: fewer pixels. Choose on
one held-out set (the distilled val) and report on another (the distilled test).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make the repository's packages importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from runtime.errors import InputError, interruptible_imports, run_cli

with interruptible_imports(__name__):
    import cv2
    import numpy as np
    from tqdm import tqdm

    from runtime import options
    from runtime.json_report import write_json
    from runtime.pipeline import TRACKING_CROPS
    from runtime.pipeline_choice import make_pipeline
    from runtime.output_paths import check_outputs, check_writable
    from training.evaluation.data import open_data, read_samples
    from training.metrics import box_pck
    from training.sample import Sample


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", action="append", required=True, help="labelled dataset spec (repeatable)")
    parser.add_argument("--limit", type=options.at_least_one, default=150, help="images per dataset (default 150)")
    parser.add_argument("--angles", type=options.comma_separated(float), default=[0.0, 45.0, 90.0, 135.0, 180.0],
                        help="turns of each image, degrees clockwise (default 0,45,90,135,180)")
    parser.add_argument("--hand-sides", type=options.comma_separated(hand_side), default=[NATIVE],
                        help="longer side of each hand's landmark box in pixels after shrinking the image, "
                             "or native (default native)")
    parser.add_argument("--crops", type=options.comma_separated(choices=TRACKING_CROPS), default=list(TRACKING_CROPS),
                        help=f"tracking crops to compare (default {','.join(TRACKING_CROPS)})")
    parser.add_argument("--frames", type=options.at_least_one, default=4,
                        help="frames of each still video; the last is measured (default 4)")
    parser.add_argument("--exports", default=options.DEFAULT_EXPORTS, help="FastHand's ONNX files")
    options.add_provider(parser, fp16=False)
    parser.add_argument("--json", type=Path, help="also write the figures here")
    return parser.parse_args(argv)


NATIVE = "native"
"""--hand-sides entry: the image as photographed."""


def hand_side(text: str) -> str | int:
    """argparse item of --hand-sides: NATIVE, or a side of at least 8 pixels (int)."""
    if text == NATIVE:
        return NATIVE
    side = int(text)
    if side < 8:
        raise ValueError(f"a hand side is at least 8 pixels, got {side}")
    return side


def shrink_scale(sample: Sample, side: str | int) -> float | None:
    """The factor that makes the sample's first hand, as photographed, side pixels on the
    longer side of its keypoints' box: 1.0 for NATIVE, None when the hand is already smaller."""
    if side == NATIVE:
        return 1.0
    keypoints = sample.hands[0].keypoints[:, :2]
    longer = float((keypoints.max(axis=0) - keypoints.min(axis=0)).max())
    return side / longer if longer >= side else None


def shrunk(image: np.ndarray, keypoints: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """The image HxWx3 uint8 and its hand's keypoints (21, 2) float64 shrunk whole by scale
    (INTER_AREA; unchanged at 1.0)."""
    if scale == 1.0:
        return image, keypoints
    height, width = image.shape[:2]
    size = (max(1, round(width * scale)), max(1, round(height * scale)))
    small = cv2.resize(image, size, interpolation=cv2.INTER_AREA)
    return small, keypoints * np.array([size[0] / width, size[1] / height])


def turned(sample: Sample, angle_deg: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The sample's image turned clockwise by angle_deg about its first hand's centre, on a
    canvas that holds the whole turned image. Returns (image HxWx3 uint8 BGR, keypoints
    (21, 2) float64 of the first hand, visible (21,) bool)."""
    hand = sample.hands[0]
    height, width = sample.image.shape[:2]
    centre = (hand.box[:2] + hand.box[2:]) / 2.0
    matrix = cv2.getRotationMatrix2D((float(centre[0]), float(centre[1])), -angle_deg, 1.0)
    corners = np.array([[0, 0, 1], [width, 0, 1], [0, height, 1], [width, height, 1]], np.float64) @ matrix.T
    low, high = corners.min(axis=0), corners.max(axis=0)
    matrix[:, 2] -= low
    size = tuple(int(np.ceil(v)) for v in high - low)
    image = cv2.warpAffine(sample.image, matrix, size, flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
    keypoints = np.column_stack([hand.keypoints[:, :2], np.ones(len(hand.keypoints))]) @ matrix.T
    return image, keypoints, hand.visible.copy()


def found_hand(hands, keypoints: np.ndarray) -> np.ndarray | None:
    """(21, 2) landmarks of the reported hand whose box holds the true hand's centre, or None."""
    centre = (keypoints.min(axis=0) + keypoints.max(axis=0)) / 2.0
    for hand in hands:
        x1, y1, x2, y2 = hand.box
        if x1 <= centre[0] <= x2 and y1 <= centre[1] <= y2:
            return np.asarray(hand.landmarks)[:, :2]
    return None


def measure(pipelines: dict, samples: list[Sample], angles: list[float], sides: list, frames: int) -> dict:
    """{crop: {side: {angle: {"hands", "found", "pck_found", "pck"}}}} of each pipeline over
    the samples (a side without any hand that large is left out)."""
    records = {crop: {side: {angle: [] for angle in angles} for side in sides} for crop in pipelines}
    with tqdm(total=len(samples) * len(angles), desc="turned hands", unit="image") as bar:
        for sample in samples:
            scales = {side: shrink_scale(sample, side) for side in sides}
            for angle in angles:
                image, keypoints, visible = turned(sample, angle)
                for side, scale in scales.items():
                    if scale is None:
                        continue
                    small, small_keypoints = shrunk(image, keypoints, scale)
                    for crop, pipeline in pipelines.items():
                        pipeline.reset()
                        for _ in range(frames):
                            result = pipeline.process(small)
                        records[crop][side][angle].append((found_hand(result.hands, small_keypoints),
                                                           small_keypoints, visible))
                bar.update()
    return {crop: {side: {angle: figures(rows) for angle, rows in by_angle.items()}
                   for side, by_angle in by_side.items() if by_angle[angles[0]]}
            for crop, by_side in records.items()}


def figures(rows: list) -> dict:
    """{"hands", "found", "pck_found", "pck"} of (landmarks or None, true (21, 2), visible) rows."""
    truth = np.stack([r[1] for r in rows])
    visible = np.stack([r[2] for r in rows])
    boxes = np.concatenate([truth.min(axis=1), truth.max(axis=1)], axis=1)
    found = np.array([r[0] is not None for r in rows])
    far = truth + 1e6
    predicted = np.stack([r[0] if r[0] is not None else far[i] for i, r in enumerate(rows)])
    pck_found = box_pck(predicted[found], truth[found], visible[found], boxes[found]) if found.any() else float("nan")
    return {"hands": len(rows), "found": float(found.mean()), "pck_found": float(pck_found),
            "pck": float(box_pck(predicted, truth, visible, boxes))}


def table(results: dict, angles: list[float]) -> str:
    """The figures as a Markdown table: one row per crop, side and angle, and one per crop and
    side over all angles."""
    lines = ["| crop | hand side | angle | hands | found | PCK@0.2 of found | PCK@0.2 (misses wrong) |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for crop, by_side in results.items():
        for side, by_angle in by_side.items():
            for angle in angles:
                f = by_angle[angle]
                lines.append(f"| {crop} | {side} | {angle:g} | {f['hands']} | {f['found']:.3f} "
                             f"| {f['pck_found']:.3f} | {f['pck']:.3f} |")
            mean = {key: float(np.mean([by_angle[a][key] for a in angles])) for key in ("found", "pck_found", "pck")}
            lines.append(f"| {crop} | {side} | mean | {sum(by_angle[a]['hands'] for a in angles)} | "
                         f"{mean['found']:.3f} | {mean['pck_found']:.3f} | {mean['pck']:.3f} |")
    return "\n".join(lines)


@run_cli
def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    check_outputs({}, {"--json": args.json})
    check_writable("--json", args.json)
    samples = [s for data in open_data(args.data, args.limit) for s in read_samples(data) if s.hands]
    if not samples:
        raise InputError(f"--data {', '.join(args.data)}: no labelled hands to turn")
    pipelines = {crop: make_pipeline("fasthand", args.exports, provider=args.provider, max_hands=1,
                                     tracking_crop=crop) for crop in args.crops}
    results = measure(pipelines, samples, args.angles, args.hand_sides, args.frames)
    print(table(results, args.angles))
    if args.json:
        report = {"data": args.data, "limit": args.limit, "frames": args.frames, "angles": args.angles,
                  "hand_sides": args.hand_sides, "exports": str(args.exports),
                  "results": {c: {str(side): {f"{a:g}": v for a, v in by_angle.items()}
                                  for side, by_angle in by_side.items()} for c, by_side in results.items()}}
        write_json(args.json, report, f"--json {args.json}")
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
