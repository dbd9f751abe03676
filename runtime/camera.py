"""Camera CLI: run the hand pipeline live or on files and show or save the results.

    python -m runtime.camera --device 0
    python -m runtime.camera --source demo --headless --output out/demo.mp4 --json out/demo.jsonl
    python -m runtime.camera --source clip.mp4 --exports exports --provider cuda
    python -m runtime.camera --source clip.mp4 --model mediapipe --headless   # peer backend
    python -m runtime.camera --source clip.mp4 --no-tracking    # detector on every frame
    python -m runtime.camera --device 0 --gestures commands      # each hand's gesture (docs/gestures.md)

Both models track by default: each hand's next crop comes from its landmarks, and the
detector runs only while fewer than --max-hands hands are followed (while one is, on every
--detection-interval-th frame: FastHand 3, the peers 1). Images and folders
of images are unrelated frames: the pipeline forgets its hands before each one.

Bad input (a camera that does not open, a file that is not a video or an image, a bad
frame, missing model files, an output that is an input or another output) prints a clear
message and exits with code 2. Ctrl-C (SIGINT) or SIGTERM stops after the current frame,
closes every output file properly and exits with 128 + the signal (130, 143), so a script
can tell a partial run from a whole one.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import signal
import sys
import time
from dataclasses import dataclass

from runtime.errors import InputError, interruptible_imports, run_cli

with interruptible_imports(__name__):
    import cv2
    import numpy as np

    from runtime import options
    from runtime.output_paths import check_outputs, check_writable
    from runtime.pipeline_choice import make_pipeline
    from runtime.drawing import draw_result
    from runtime.frame_format import as_bgr_frame
    from runtime.outputs import JsonLinesOutput, VideoOutput
    from runtime.sources import DEMO_FRAMES, open_source
    from runtime.stop_signals import StopSignals

WINDOW = "FastHand"
HEADLESS_VIDEO = "out/camera.mp4"
HEADLESS_JSON = "out/camera.jsonl"
PROGRESS_EVERY = 100


def gui_available() -> bool:
    """True when OpenCV can open a window here (a GUI backend is built in and a display exists)."""
    info = cv2.getBuildInformation()
    gui_lines = [line for line in info.splitlines() if line.strip().startswith("GUI:")]
    if not gui_lines or gui_lines[0].split(":", 1)[1].strip().upper() == "NONE":
        return False
    if sys.platform.startswith("linux"):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


def camera_index(text: str) -> int:
    """--device value -> camera index; argparse error for negative or non-numeric values
    (a negative index crashes OpenCV's capture)."""
    try:
        index = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a camera index: give 0, 1, ... "
                                         "(use --source for a file or a stream)") from None
    if index < 0:
        raise argparse.ArgumentTypeError(f"{index} is not a camera index: give 0 or more")
    return index


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m runtime.camera", description=__doc__.split("\n\n")[0])
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--device", type=camera_index, default=None, help="camera index (default 0 when no --source)")
    where.add_argument("--source", default=None, help="video file, image file, folder of images, or 'demo'")
    options.add_model(parser)
    options.add_folders(parser)
    options.add_provider(parser, engine=True)
    options.add_detection(parser)
    options.add_smoothing(parser)
    options.add_gestures(parser)
    parser.add_argument("--no-stabilize", action="store_true", help="do not smooth boxes over frames (fasthand)")
    parser.add_argument("--output", default=None, help="write the annotated video here (.mp4, .avi)")
    parser.add_argument("--json", default=None, help="write one JSON line of results per frame here")
    parser.add_argument("--headless", action="store_true", help="no window (files only)")
    parser.add_argument("--max-frames", type=options.at_least_one, default=None, help="stop after N frames")
    return parser


def _say(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


@dataclass
class Outputs:
    """Where results go: optional video and JSON Lines files, and whether a window shows them."""

    video: VideoOutput | None
    jsonl: JsonLinesOutput | None
    show: bool
    banner: str | None

    def close(self) -> None:
        """Close the JSON Lines file, the window, then the video (which may raise OutputError
        when it cannot be read back: the other outputs are closed by then)."""
        if self.jsonl:
            self.jsonl.close()
        if self.show:
            cv2.destroyAllWindows()
        if self.video:
            self.video.close()


def show_frame(canvas: np.ndarray, outputs: Outputs) -> bool:
    """Show a frame in the window; returns True when the user pressed q or Esc.

    A window that cannot open turns the window off (with a message) instead of failing.
    """
    try:
        cv2.imshow(WINDOW, canvas)
        return cv2.waitKey(1) & 0xFF in (ord("q"), 27)
    except cv2.error as exc:
        _say(f"cannot show a window ({str(exc).strip().splitlines()[-1]}); going on without one")
        outputs.show = False
        return False


def frame_loop(source, pipeline, outputs: Outputs, max_frames: int | None, stop: StopSignals,
               totals: list[float]) -> None:
    """Run a HandPipeline or PeerPipeline until the source ends, max_frames, q/Esc or a stop signal.

    Appends each frame's pipeline time (ms) to totals.
    """
    fps, last = 0.0, time.perf_counter()
    pipeline.reset(frame_rate=source.fps)
    for frame in source:
        frame, _ = as_bgr_frame(frame)
        if not source.sequential:
            pipeline.reset()
        result = pipeline.process(frame)
        now = time.perf_counter()
        rate = 1.0 / max(now - last, 1e-6)
        fps, last = (0.9 * fps + 0.1 * rate if totals else rate), now
        totals.append(result.time_ms["total"])
        if outputs.jsonl:
            record = result.to_json()
            if source.frame_name is not None:
                record["image"] = source.frame_name
            outputs.jsonl.write(record)
        if outputs.video or outputs.show:
            canvas = draw_result(frame.copy(), result, fps=fps, warning=outputs.banner)
            if outputs.video:
                outputs.video.write(canvas)
            if outputs.show and show_frame(canvas, outputs):
                break
        if len(totals) % PROGRESS_EVERY == 0:
            _say(f"frame {len(totals)}: {fps:.1f} FPS")
        if stop.stopped or (max_frames and len(totals) >= max_frames):
            break


def run(args: argparse.Namespace) -> int:
    """The CLI's work; raises runtime.errors.FastHandError on bad input. Returns the exit code."""
    show = not args.headless
    if show and not gui_available():
        _say("OpenCV has no GUI here (opencv-python-headless or no display): no window, writing files instead")
        show = False
        if args.output is None and args.json is None:
            args.output, args.json = HEADLESS_VIDEO, HEADLESS_JSON

    if args.int8 and args.model != "fasthand":
        raise InputError("--int8 runs FastHand's int8 files: it needs --model fasthand")
    folder = args.exports if args.model == "fasthand" else args.peer_models
    pipeline = make_pipeline(args.model, folder, provider=args.provider, max_hands=args.max_hands,
                             detection_threshold=args.detection_threshold, allow_fallback=args.allow_fallback,
                             fp16=args.fp16, stabilize=not args.no_stabilize, tracking=args.tracking,
                             tracking_confidence=args.tracking_confidence, follow_confidence=args.follow_confidence,
                             smoothing=args.smoothing,
                             gestures=args.gestures, tracking_crop=args.tracking_crop,
                             intra_op_threads=args.threads, spinning=args.spin, int8=args.int8,
                             refine=args.refine, detection_interval=args.detection_interval,
                             frame_probe=args.frame_probe)
    described = pipeline.describe()
    check_outputs({"--source": args.source, **{f"--{described.name} {role} model": path
                                               for role, path in described.files.items()}},
                  {"--output": args.output, "--json": args.json})
    check_writable("--output", args.output)
    check_writable("--json", args.json)
    mode = described.mode_text()
    _say(f"model: {described.label} ({mode}, {described.thresholds_text()}, smoothing {args.smoothing}), "
         f"provider: {described.provider} "
         f"(requested {args.provider})")
    banner = "RANDOM WEIGHTS: untrained models, results are meaningless" if described.warnings else None
    spec = args.source if args.source is not None else (args.device if args.device is not None else 0)
    stop, totals = StopSignals(), []
    with contextlib.ExitStack() as stack:
        source = stack.enter_context(open_source(spec, demo_frames=args.max_frames or DEMO_FRAMES))
        _say(f"source: {source.name}")
        outputs = Outputs(VideoOutput(args.output, source.fps) if args.output else None, None, show, banner)
        stack.callback(outputs.close)
        outputs.jsonl = JsonLinesOutput(args.json) if args.json else None
        stack.enter_context(stop)
        try:
            frame_loop(source, pipeline, outputs, args.max_frames, stop, totals)
        except KeyboardInterrupt:
            stop.signum = signal.SIGINT
    if stop.stopped:
        _say("interrupted: stopped cleanly, outputs closed")
    if source.skipped:
        _say(f"skipped {len(source.skipped)} images that cannot be decoded: {', '.join(source.skipped[:5])}"
             + (" ..." if len(source.skipped) > 5 else ""))
    median = float(np.median(totals)) if totals else float("nan")
    _say(f"{len(totals)} frames, median {median:.2f} ms per frame in the pipeline, provider {pipeline.provider}")
    for label, out in (("video", outputs.video), ("json", outputs.jsonl)):
        if out:
            _say(f"{label}: {out.path} ({out.frames if label == 'video' else out.lines} frames)")
    return 128 + stop.signum if stop.stopped else 0


@run_cli
def main(argv: list[str] | None = None) -> int:
    """Parse arguments and run (errors become exit codes: runtime.errors.run_cli)."""
    logging.basicConfig(level=logging.WARNING, format="%(message)s")
    return run(build_parser().parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
