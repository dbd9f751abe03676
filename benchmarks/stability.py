"""Landmark stability on video: jitter, error, lag and frames off the hand, per smoothing.

    benchmarks/stability.py                                   # demo clip, fasthand, every preset
    benchmarks/stability.py --clips demo,CLIP.mp4 --models fasthand,mediapipe --json out/stability.json
    benchmarks/stability.py --speeds 1,2,3                    # the demo clip 1x, 2x and 3x as fast

Every pipeline (--models) runs in tracking mode over every clip (--clips: "demo" is the
shipped rendered clip with true labels; others are video files) once per speed (--speeds:
speed k keeps every k-th frame, so the hand moves k times as far between frames at the same
frame rate), without smoothing; each smoothing of --smoothing (a preset name, or
MIN_CUTOFF:BETA for other One-Euro settings) is then applied to the hands it reported,
which is exactly what the pipeline gives with that smoothing, since tracking follows the
unsmoothed landmarks (tests/test_landmark_filter.py checks it). Reported per run
(training/evaluation/video_stability.py): frames with a hand; jitter (mean |second
difference| / hand size); on the demo clip the error against the true landmarks (mean
distance / hand size) and the lag (frames) at which the landmarks fit the truth best; on
other clips, when the reference pipeline (--reference, the official MediaPipe by default)
is among the models, each other pipeline's distance from its landmarks and the number of
frames with a hand more than 0.5 hand sizes from all of the reference's hands.
The reference is taken unsmoothed unless --smooth-reference (then with the default preset).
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
    from runtime.json_report import write_json
    from runtime.landmark_filter import SMOOTHING_PRESETS, LandmarkSmoother, SmoothingConfig, smoothing_config
    from runtime.output_paths import check_outputs, check_writable
    from runtime.pipeline_choice import LABELS, make_pipeline
    from runtime.results import FrameResult
    from runtime.sources import DemoSource, read_frames
    from training.evaluation.video_stability import (Tracks, as_references, finite_mean, jitter, lag,
                                                     off_hand_frames, reference_errors)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="benchmarks/stability.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("--clips", type=options.comma_separated(), default=["demo"],
                        help="comma-separated clips: 'demo' or video files (default demo)")
    options.add_models(parser, "fasthand")
    options.add_folders(parser)
    options.add_provider(parser, fallback=False, fp16=False)
    parser.add_argument("--max-hands", type=options.at_least_one, default=options.DEFAULT_MAX_HANDS,
                        help=f"most hands per frame (default {options.DEFAULT_MAX_HANDS})")
    options.add_tracking_crop(parser)
    options.add_detection_interval(parser)
    parser.add_argument("--smoothing", type=options.comma_separated(), default=list(SMOOTHING_PRESETS),
                        help=f"comma-separated presets of {', '.join(SMOOTHING_PRESETS)} or MIN_CUTOFF:BETA "
                             "One-Euro settings (default: every preset)")
    parser.add_argument("--speeds", type=options.comma_separated(options.at_least_one), default=[1],
                        help="comma-separated frame steps of at least 1 (default 1)")
    parser.add_argument("--reference", default="mediapipe", help="pipeline the others are compared with on clips "
                                                                 "without labels (default mediapipe)")
    parser.add_argument("--smooth-reference", action="store_true",
                        help="smooth the reference pipeline too (default: its raw landmarks)")
    parser.add_argument("--max-frames", type=options.at_least_one, default=None, help="frames per clip at most")
    parser.add_argument("--json", default=None, help="write the report here")
    return parser


def parse_smoothing(text: str) -> SmoothingConfig | None:
    """A preset name or "MIN_CUTOFF:BETA" -> its SmoothingConfig (None: off); InputError otherwise."""
    try:
        if ":" in text:
            min_cutoff, beta = (float(part) for part in text.split(":"))
            return SmoothingConfig(min_cutoff=min_cutoff, beta=beta)
        return smoothing_config(text)
    except ValueError as err:
        raise InputError(f"--smoothing {text!r}: {err}; give a preset ({', '.join(SMOOTHING_PRESETS)}) "
                         "or MIN_CUTOFF:BETA") from None


def clip_frames(spec: str, max_frames: int | None) -> tuple[list[np.ndarray], list[list[np.ndarray]] | None, float]:
    """The frames of one clip, its true landmarks per frame (the demo clip; None for others)
    and its frames per second."""
    if spec == "demo":
        source = DemoSource()
        samples = list(source.samples())[:max_frames]
        truth = [[hand.keypoints.astype(np.float64) for hand in s.hands if hand.visible.any()] for s in samples]
        return [s.image for s in samples], truth, source.fps
    frames, fps = read_frames(spec, max_frames or 0)
    return frames, None, fps


def open_pipeline(args, model: str):
    """One pipeline of --models in tracking mode, without smoothing."""
    folder = args.exports if model == "fasthand" else args.peer_models
    return make_pipeline(model, folder, provider=args.provider, max_hands=args.max_hands,
                         tracking_crop=args.tracking_crop, detection_interval=args.detection_interval)


def run_pipeline(pipeline, frames: list[np.ndarray], label: str) -> list[FrameResult]:
    """The FrameResults of one pipeline over frames, from a fresh start."""
    pipeline.reset()
    return [pipeline.process(frame)
            for frame in tqdm(frames, desc=label, unit="frame", leave=False, file=sys.stderr, dynamic_ncols=True)]


def smoothed_tracks(results: list[FrameResult], config: SmoothingConfig | None, frame_rate: float) -> Tracks:
    """The Tracks of unsmoothed results after a LandmarkSmoother with config."""
    smoother, tracks = LandmarkSmoother(config, frame_rate), Tracks()
    for result in results:
        tracks.add(FrameResult(result.frame_index, smoother(result.hands)))
    return tracks


def figures(tracks: Tracks, truth, reference: Tracks | None) -> dict:
    """The report row of one run (module docstring)."""
    row = {"frames": len(tracks.frames), "frames_with_hand": tracks.frames_with_hand(), "jitter": jitter(tracks)}
    if truth is not None:
        row["error"] = finite_mean(reference_errors(tracks, truth))
        row["lag_frames"] = lag(tracks, truth)
    if reference is not None:
        refs = as_references(reference)
        row["distance_from_reference"] = finite_mean(reference_errors(tracks, refs))
        row["off_hand_frames"] = off_hand_frames(tracks, refs)
    return row


def benchmark(args) -> dict:
    """Every row of the report (module docstring), with the machine's load."""
    clips, speeds = args.clips, args.speeds
    presets = {text: parse_smoothing(text) for text in args.smoothing}
    pipelines = {model: open_pipeline(args, model) for model in args.models}
    rows = []
    for clip in clips:
        all_frames, all_truth, fps = clip_frames(clip, args.max_frames)
        for speed in speeds:
            frames, truth = all_frames[::speed], all_truth[::speed] if all_truth is not None else None
            found = {model: run_pipeline(pipeline, frames, f"{Path(clip).name} x{speed} {model}")
                     for model, pipeline in pipelines.items()}
            reference = None
            if args.reference in found and truth is None:
                smoothing = SMOOTHING_PRESETS["default"] if args.smooth_reference else None
                reference = smoothed_tracks(found[args.reference], smoothing, fps)
            for model, results in found.items():
                for name, config in presets.items():
                    rows.append({"clip": clip, "speed": speed, "model": model, "smoothing": name,
                                 **figures(smoothed_tracks(results, config, fps), truth,
                                           reference if model != args.reference else None)})
    return {"rows": rows, "tracking_crop": args.tracking_crop, "load_average_1min": os.getloadavg()[0],
            "cpus": os.cpu_count()}


def format_report(report: dict) -> str:
    """A table of the rows (one line per clip, speed, model and smoothing)."""
    columns = ("frames_with_hand", "jitter", "error", "lag_frames", "distance_from_reference", "off_hand_frames")
    heads = ("hand%", "jitter", "error", "lag", "dist_ref", "off_hand")
    lines = [f"{'clip':28} {'x':>2} {'model':14} {'smoothing':9} " + " ".join(f"{h:>8}" for h in heads)]
    for row in report["rows"]:
        cells = []
        for key in columns:
            value = row.get(key)
            cells.append(f"{'-':>8}" if value is None else f"{100 * value:8.1f}" if key == "frames_with_hand"
                         else f"{value:8d}" if isinstance(value, int) else f"{value:8.4f}")
        lines.append(f"{Path(row['clip']).name[:28]:28} {row['speed']:>2} {LABELS[row['model']][:14]:14} "
                     f"{row['smoothing']:9} " + " ".join(cells))
    lines.append(f"jitter, error, dist_ref: hand sizes; lag: frames. 1-min load average at the end "
                 f"{report['load_average_1min']:.1f} on {report['cpus']} CPUs")
    return "\n".join(lines)


@run_cli
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    check_outputs({f"--clips {clip}": clip for clip in args.clips if clip != "demo"},
                  {"--json": args.json})
    check_writable("--json", args.json)
    report = benchmark(args)
    print(format_report(report))
    if args.json:
        write_json(args.json, report, f"--json {args.json}")
        print(f"wrote {args.json}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
