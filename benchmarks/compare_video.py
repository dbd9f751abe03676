"""Two pipelines side by side on one clip: an overlay video and a plot of where they differ.

    benchmarks/compare_video.py CLIP.mp4                               # fasthand against mediapipe
    benchmarks/compare_video.py CLIP.mp4 --models fasthand,mediapipe --smoothing off --output out/cmp.mp4

Both pipelines (--models A,B) run in tracking mode over the clip's frames. The video shows
A's overlay (boxes, landmarks, track ids, L/R) left of B's, each titled. The PNG has two
panels against the frame index: the distance of A's landmarks from B's (mean over
landmarks, in B's hand sizes, of A's hands on one of B's: training/evaluation/
video_stability.py reference_errors), the frames where A has a hand off all of B's (a
false or drifted hand), and each pipeline's jitter (mean |second difference| / hand
size). The printed summary has their means, frames with a hand, and A's frames off B's hand.
--smoothing applies to both pipelines (default: the default preset, as runtime.camera).
"""

from __future__ import annotations

import argparse
import contextlib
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
    from runtime.drawing import draw_result, draw_title
    from runtime.json_report import write_json
    from runtime.output_paths import check_outputs, check_writable
    from runtime.outputs import VideoOutput
    from runtime.pipeline_choice import LABELS, make_pipeline
    from runtime.sources import open_source
    from training.evaluation.video_stability import (OFF_HAND, Tracks, as_references, finite_mean, frame_jitter,
                                                     jitter, off_hand_flags, reference_errors)
    from training.plots import plt, save_figure


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="benchmarks/compare_video.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("clip", help="a video file (or 'demo')")
    options.add_models(parser, "fasthand,mediapipe")
    options.add_folders(parser)
    options.add_provider(parser, fallback=False, fp16=False)
    parser.add_argument("--max-hands", type=options.at_least_one, default=options.DEFAULT_MAX_HANDS,
                        help=f"most hands per frame (default {options.DEFAULT_MAX_HANDS})")
    options.add_smoothing(parser)
    parser.add_argument("--max-frames", type=options.at_least_one, default=None, help="stop after N frames")
    parser.add_argument("--output", default=None, help="side-by-side video (default out/compare_<clip>.mp4)")
    parser.add_argument("--plot", default=None, help="PNG plot (default: the video's path with .png)")
    parser.add_argument("--json", default=None, help="also write the summary and per-frame figures here")
    return parser


def side_by_side(panels: list[np.ndarray]) -> np.ndarray:
    """HxWx3 panels scaled to the first one's height and put left to right."""
    height = panels[0].shape[0]
    scaled = [p if p.shape[0] == height else cv2.resize(p, (round(p.shape[1] * height / p.shape[0]), height))
              for p in panels]
    return np.hstack(scaled)


def plot(distance: np.ndarray, off_hand: np.ndarray, jitters: dict[str, np.ndarray], labels: tuple[str, str],
         path: Path) -> None:
    """The two-panel PNG of the module docstring (off_hand: (N,) bool frames with a hand off B's)."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(11, 6), sharex=True)
    top.plot(distance, lw=1, color="tab:purple", label="distance of its hands on one of B's")
    frames = np.flatnonzero(off_hand)
    top.plot(frames, np.full(len(frames), OFF_HAND), "|", color="tab:red", ms=8, label="a hand off all of B's")
    top.set_ylim(0, OFF_HAND * 1.1)
    top.set_ylabel("hand sizes")
    top.set_title(f"{labels[0]} (A) landmarks against {labels[1]} (B)")
    top.legend(loc="upper right")
    for label, values in jitters.items():
        bottom.plot(values, lw=1, label=label)
    bottom.set_ylabel("hand sizes")
    bottom.set_xlabel("frame")
    bottom.set_title("jitter: |second difference| / hand size")
    bottom.legend(loc="upper right")
    save_figure(fig, (top, bottom), path)


def compare(args) -> dict:
    """Run both pipelines, write the video and the plot; returns the summary."""
    if len(args.models) != 2:
        raise InputError(f"--models {','.join(args.models)}: give exactly two pipelines, e.g. fasthand,mediapipe")
    video = Path(args.output or f"out/compare_{Path(args.clip).stem}.mp4")
    png = Path(args.plot or video.with_suffix(".png"))
    check_outputs({"clip": args.clip}, {"--output": video, "--plot": png, "--json": args.json})
    for flag, path in (("--output", video), ("--plot", png), ("--json", args.json)):
        check_writable(flag, path)
    pipelines = {}
    for model in args.models:
        folder = args.exports if model == "fasthand" else args.peer_models
        pipelines[model] = make_pipeline(model, folder, provider=args.provider, max_hands=args.max_hands,
                                         smoothing=args.smoothing)
    tracks = {model: Tracks() for model in args.models}
    with contextlib.ExitStack() as stack:
        source = stack.enter_context(open_source(args.clip))
        writer = VideoOutput(video, source.fps)
        stack.callback(writer.close)
        for pipeline in pipelines.values():
            pipeline.reset(frame_rate=source.fps)
        for index, frame in enumerate(tqdm(source, desc="compare", unit="frame", file=sys.stderr)):
            panels = []
            for model, pipeline in pipelines.items():
                result = pipeline.process(frame)
                tracks[model].add(result)
                panel = draw_result(frame.copy(), result)
                draw_title(panel, LABELS[model])
                panels.append(panel)
            writer.write(side_by_side(panels))
            if args.max_frames and index + 1 >= args.max_frames:
                break
    first, second = args.models
    reference = as_references(tracks[second])
    distance = reference_errors(tracks[first], reference)
    jitters = {LABELS[m]: frame_jitter(t) for m, t in tracks.items()}
    off_hand = off_hand_flags(tracks[first], reference)
    plot(distance, off_hand, jitters, (LABELS[first], LABELS[second]), png)
    return {"clip": args.clip, "video": str(video), "plot": str(png), "smoothing": args.smoothing,
            "frames": len(tracks[first].frames),
            "models": {m: {"label": LABELS[m], "frames_with_hand": t.frames_with_hand(), "jitter": jitter(t)}
                       for m, t in tracks.items()},
            "distance": None if np.isnan(mean_distance := finite_mean(distance)) else mean_distance,
            "off_hand_frames": int(off_hand.sum()),
            "per_frame": {"distance": [None if np.isnan(v) else float(v) for v in distance],
                          **{m: [None if np.isnan(v) else float(v) for v in frame_jitter(t)]
                             for m, t in tracks.items()}}}


@run_cli
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    summary = compare(args)
    first, second = args.models
    for model, figures in summary["models"].items():
        print(f"{figures['label']:16} frames with a hand {100 * figures['frames_with_hand']:5.1f}%  "
              f"jitter {figures['jitter']:.4f} hand sizes")
    distance = "n/a" if summary["distance"] is None else f"{summary['distance']:.3f}"
    print(f"{LABELS[first]} from {LABELS[second]}: mean distance {distance} hand sizes, "
          f"{summary['off_hand_frames']} of {summary['frames']} frames off its hands "
          f"(smoothing {summary['smoothing']})")
    print(f"wrote {summary['video']} and {summary['plot']}", file=sys.stderr)
    if args.json:
        write_json(args.json, summary, f"--json {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
