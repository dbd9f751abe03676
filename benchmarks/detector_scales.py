"""How often the detector finds a hand, by the hand's size in the detector's input.

    benchmarks/detector_scales.py --clips CLIP.mkv,CLIP2.mp4 [--json out/scales.json] [--plot out/scales.png]
    benchmarks/detector_scales.py --data labels:data/distilled/val --zooms 1,2,4

Each hand is looked at through windows of the frame zoomed by each factor of --zooms: a
window of (frame width / z, frame height / z), centred on the hand and moved inside the
frame, given to FastHand's detector (its calibrated threshold, or --threshold) as a frame of
its own. The hand counts as found at that zoom when a detection overlaps its box by IoU >=
MATCH_IOU (the pipeline evaluation's, training/evaluation/full_pipeline.py). Zoom 1 is the
frame as the pipeline sees it; larger zooms show the same hand bigger, in the same room, so
a rate that falls and rises again with the zoom shows sizes the detector handles badly in
that context, not a lack of pixels. Reported per set: the share found at each zoom, and the share
found per band of the hand's longer side in detector-input pixels (SIZE_BANDS, the
letterbox scale of each window), over every zoom; --plot draws both.

Hands: with --data SPEC (training/datasets specs) the labelled hands; with --clips, the hands
the official MediaPipe Hands finds on every --every-th frame of each video, each frame a
still (no tracking), so the detector is measured on the hands a user sees MediaPipe report.
Exit code 2 on bad input (a clip that cannot be read, a bad spec, missing exports or peer
models, an unwritable output).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make the repository's packages importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from runtime.errors import InputError, interruptible_imports, run_cli

with interruptible_imports(__name__):
    import numpy as np
    from tqdm import tqdm

    from runtime import options
    from runtime.boxes import box_iou
    from runtime.output_paths import check_outputs, check_writable
    from runtime.pipeline import HandPipeline
    from runtime.pipeline_choice import make_pipeline
    from runtime.sources import open_source
    from training.evaluation.data import open_data, read_samples
    from training.evaluation.full_pipeline import MATCH_IOU
    from runtime.json_report import write_json

DEFAULT_ZOOMS = (1.0, 1.5, 2.0, 3.0, 5.0)
SIZE_BANDS = (0.0, 24.0, 48.0, 96.0, 192.0, float("inf"))
"""Bands of a hand's longer side in detector-input pixels: [0, 24), [24, 48), ... [192, inf)."""
MAX_DETECTIONS = 10
"""Detections per window kept (more than the pipeline's two: any of them may be the hand)."""


def zoom_window(box: np.ndarray, frame_size: tuple[int, int], zoom: float) -> tuple[int, int, int, int]:
    """The window (x0, y0, x1, y1), integer frame pixels, of a frame of frame_size (width,
    height) zoomed by zoom >= 1: (width / zoom) x (height / zoom), centred on box (4,) x1, y1,
    x2, y2, moved inside the frame."""
    width, height = frame_size
    w, h = max(1, int(round(width / zoom))), max(1, int(round(height / zoom)))
    cx, cy = (box[0] + box[2]) / 2.0, (box[1] + box[3]) / 2.0
    x0 = int(np.clip(round(cx - w / 2.0), 0, width - w))
    y0 = int(np.clip(round(cy - h / 2.0), 0, height - h))
    return x0, y0, x0 + w, y0 + h


def input_side(box: np.ndarray, window: tuple[int, int, int, int], input_size: int) -> float:
    """The longer side of box (4,) in the detector's input pixels when window (x0, y0, x1, y1)
    is letterboxed into input_size x input_size."""
    scale = input_size / max(window[2] - window[0], window[3] - window[1])
    return float(max(box[2] - box[0], box[3] - box[1]) * scale)


def band_label(low: float, high: float) -> str:
    """'24-48 px' style name of a SIZE_BANDS band."""
    return f">= {low:g} px" if high == float("inf") else f"{low:g}-{high:g} px"


def found_in_window(detector, frame: np.ndarray, box: np.ndarray, window: tuple[int, int, int, int]) -> bool:
    """Whether the detector, given the window of a BGR frame as its frame, finds box (4,
    frame pixels) at IoU >= MATCH_IOU."""
    x0, y0, x1, y1 = window
    shifted = (np.asarray(box, np.float32) - np.array([x0, y0, x0, y0], np.float32))
    detections = detector.detect(np.ascontiguousarray(frame[y0:y1, x0:x1]))
    return bool(detections) and float(box_iou(shifted, np.stack([d.box for d in detections])).max()) >= MATCH_IOU


def measure_hands(detector, hands, zooms, input_size: int, label: str) -> dict:
    """Found rates of (frame, box) pairs hands at each zoom and per SIZE_BANDS band (module
    docstring). Returns {"hands", "by_zoom": {zoom: rate}, "by_size": {band: {"windows",
    "found", "rate"}}}."""
    found = {zoom: 0 for zoom in zooms}
    bands = {band_label(lo, hi): [0, 0] for lo, hi in zip(SIZE_BANDS[:-1], SIZE_BANDS[1:])}
    count = 0
    for frame, box in tqdm(hands, desc=label, unit="hand", leave=False, file=sys.stderr, dynamic_ncols=True):
        count += 1
        size = (frame.shape[1], frame.shape[0])
        for zoom in zooms:
            window = zoom_window(box, size, zoom)
            hit = found_in_window(detector, frame, box, window)
            found[zoom] += hit
            side = input_side(box, window, input_size)
            band = next(band_label(lo, hi) for lo, hi in zip(SIZE_BANDS[:-1], SIZE_BANDS[1:]) if lo <= side < hi)
            bands[band][0] += 1
            bands[band][1] += hit
    return {"hands": count, "by_zoom": {f"{zoom:g}": found[zoom] / count if count else None for zoom in zooms},
            "by_size": {band: {"windows": n, "found": k, "rate": k / n if n else None} for band, (n, k) in bands.items()}}


def labelled_hands(spec: str):
    """(image, box (4,) float32) of every labelled hand of a dataset spec."""
    for sample in read_samples(open_data([spec], 0)[0]):
        for hand in sample.hands:
            yield sample.image, np.asarray(hand.box, np.float32)


def reference_hands(clip: str, reference, every: int):
    """(frame, box (4,) float32) of every hand the reference pipeline finds on every every-th
    frame of a video, each frame a still."""
    with open_source(clip) as source:
        for index, frame in enumerate(source):
            if index % every:
                continue
            reference.reset()
            for hand in reference.process(frame).hands:
                yield frame, np.asarray(hand.box, np.float32)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="benchmarks/detector_scales.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("--clips", type=options.comma_separated(), default=[],
                        help="comma-separated video files; their hands are the official MediaPipe's")
    parser.add_argument("--data", action="append", default=[], metavar="SPEC",
                        help="a labelled dataset spec (repeatable), e.g. labels:data/distilled/val")
    parser.add_argument("--zooms", type=options.comma_separated(float), default=list(DEFAULT_ZOOMS),
                        help="comma-separated zoom factors of at least 1 (default "
                             f"{','.join(f'{z:g}' for z in DEFAULT_ZOOMS)})")
    parser.add_argument("--every", type=options.at_least_one, default=6, help="clips: every N-th frame (default 6)")
    parser.add_argument("--threshold", type=options.unit_interval, default=None,
                        help="least detector score (default: the calibrated one of the detector file)")
    options.add_folders(parser)
    parser.add_argument("--json", default=None, help="write the report here")
    parser.add_argument("--plot", default=None, help="write a PNG of the found rates here")
    return parser


def benchmark(args) -> dict:
    """The report: the detector's threshold and, per set (a clip or a --data spec), measure_hands."""
    if any(zoom < 1.0 for zoom in args.zooms):
        raise InputError(f"--zooms {args.zooms}: every zoom must be at least 1 (1 = the whole frame)")
    if not args.clips and not args.data:
        raise InputError("nothing to measure: give --clips and/or --data")
    pipeline = HandPipeline(args.exports, max_hands=MAX_DETECTIONS, tracking=False,
                            detection_threshold=args.threshold, frame_probe=False)
    detector, input_size = pipeline.detector, pipeline.detector_session.info.input_size[0]
    reference = make_pipeline("mediapipe", args.peer_models, tracking=False) if args.clips else None
    sets = {}
    for clip in args.clips:
        sets[clip] = measure_hands(detector, reference_hands(clip, reference, args.every), args.zooms, input_size,
                                   Path(clip).name)
    for spec in args.data:
        sets[spec] = measure_hands(detector, labelled_hands(spec), args.zooms, input_size, spec)
    return {"threshold": detector.score_threshold, "match_iou": MATCH_IOU, "zooms": list(args.zooms),
            "every": args.every, "sets": sets, "load_average_1min": os.getloadavg()[0]}


def pooled(report: dict) -> dict:
    """by_zoom and by_size over every set of the report, weighted by hands / windows."""
    hands = sum(s["hands"] for s in report["sets"].values())
    by_zoom = {z: (sum(s["by_zoom"][z] * s["hands"] for s in report["sets"].values() if s["hands"]) / hands
                   if hands else None) for z in next(iter(report["sets"].values()))["by_zoom"]}
    by_size = {}
    for band in next(iter(report["sets"].values()))["by_size"]:
        n = sum(s["by_size"][band]["windows"] for s in report["sets"].values())
        k = sum(s["by_size"][band]["found"] for s in report["sets"].values())
        by_size[band] = {"windows": n, "found": k, "rate": k / n if n else None}
    return {"hands": hands, "by_zoom": by_zoom, "by_size": by_size}


def format_report(report: dict) -> str:
    """Two tables, one line per set and one for all sets pooled: the found rate at each zoom,
    and per band of the hand's size in the detector's input (rate and windows)."""
    zooms = list(next(iter(report["sets"].values()))["by_zoom"])
    bands = list(next(iter(report["sets"].values()))["by_size"])
    rate = lambda value: "    -" if value is None else f"{value:5.2f}"  # noqa: E731
    rows = {**report["sets"], "all": pooled(report)} if len(report["sets"]) > 1 else report["sets"]
    lines = [f"detector threshold {report['threshold']:.4f}; found = a detection at IoU >= {report['match_iou']:g}",
             f"{'hands found, by zoom':36} {'hands':>5} " + " ".join(f"x{z:>4}" for z in zooms)]
    for name, figures in rows.items():
        lines.append(f"{Path(name).name[:36]:36} {figures['hands']:5d} "
                     + " ".join(rate(figures["by_zoom"][z]) for z in zooms))
    lines.append(f"{'by side in the input (windows)':36} " + " ".join(f"{band:>14}" for band in bands))
    for name, figures in rows.items():
        cells = (f"{rate(c['rate'])} ({c['windows']:>5})" for c in figures["by_size"].values())
        lines.append(f"{Path(name).name[:36]:36} " + " ".join(f"{cell:>14}" for cell in cells))
    lines.append(f"1-min load average at the end {report['load_average_1min']:.1f}")
    return "\n".join(lines)


def plot_report(report: dict, png_path: str) -> None:
    """Found rate against zoom, and against the band of the hand's input size, per set."""
    from training.plots import plt, save_figure

    fig, (by_zoom, by_size) = plt.subplots(1, 2, figsize=(12, 4.5))
    for name, figures in report["sets"].items():
        label = f"{Path(name).name[:30]} ({figures['hands']})"
        zooms = [float(z) for z in figures["by_zoom"]]
        by_zoom.plot(zooms, [np.nan if v is None else v for v in figures["by_zoom"].values()], marker="o", label=label)
        by_size.plot(range(len(figures["by_size"])), [np.nan if c["rate"] is None else c["rate"]
                                                      for c in figures["by_size"].values()], marker="o", label=label)
    by_zoom.set_xlabel("zoom (1 = the whole frame)")
    by_zoom.set_ylabel("hands found")
    bands = list(next(iter(report["sets"].values()))["by_size"])
    by_size.set_xticks(range(len(bands)), bands, fontsize=8)
    by_size.set_xlabel("hand's longer side in the detector's input")
    by_size.set_title(f"detector threshold {report['threshold']:.3f}", fontsize=9)
    for ax in (by_zoom, by_size):
        ax.set_ylim(0, 1)
    by_size.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5))
    save_figure(fig, (by_zoom, by_size), Path(png_path))


@run_cli
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    check_outputs({f"--clips {clip}": clip for clip in args.clips}, {"--json": args.json, "--plot": args.plot})
    check_writable("--json", args.json)
    check_writable("--plot", args.plot)
    report = benchmark(args)
    print(format_report(report))
    if args.json:
        write_json(Path(args.json), report, "--json")
        print(f"wrote {args.json}", file=sys.stderr)
    if args.plot:
        plot_report(report, args.plot)
        print(f"wrote {args.plot}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
