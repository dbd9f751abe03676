"""Soak test: many frames through one pipeline, resident memory sampled as it goes.

    benchmarks/soak.py --frames 10000 --every 1000 [--model fasthand] [--source demo|PATH] [--json out/soak.json]

The source's frames are read into memory once (the demo clip by default) and played in a
loop, first in tracking mode, then with the detector on every frame. Every --every frames
the process's resident set size (RSS, from /proc/self/status, else the peak from
getrusage) is recorded. The figure is the growth from the first sample to the last, in
percent: a leak shows as steady growth (the target is below 5%).
"""

from __future__ import annotations

import argparse
import itertools
import resource
import sys
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make the repository's packages importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from runtime.errors import InputError, interruptible_imports, run_cli

with interruptible_imports(__name__):
    from tqdm import tqdm

    from runtime import options
    from runtime.json_report import write_json
    from runtime.output_paths import check_writable
    from runtime.pipeline_choice import make_pipeline
    from runtime.sources import open_source

CACHED_FRAMES = 300
"""Most distinct frames read from the source (they are played in a loop)."""


def rss_mb() -> float:
    """Resident memory of this process now, MiB (Linux /proc; elsewhere the peak so far)."""
    status = Path("/proc/self/status")
    if status.is_file():
        for line in status.read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (1024 * 1024) if sys.platform == "darwin" else peak / 1024


def soak(pipeline, frames: list, count: int, every: int, label: str) -> dict:
    """Run count frames (frames in a loop) through pipeline; RSS every `every` frames.

    Returns {"samples": [[frames done, MiB], ...], "growth_percent", "hands_per_frame"}.
    """
    samples, hands = [], 0
    for done, frame in enumerate(tqdm(itertools.islice(itertools.cycle(frames), count), total=count,
                                      desc=label, unit="frame", file=sys.stderr), start=1):
        hands += len(pipeline.process(frame).hands)
        if done % every == 0:
            samples.append([done, round(rss_mb(), 1)])
    first, last = samples[0][1], samples[-1][1]
    return {"samples": samples, "growth_percent": round(100.0 * (last - first) / first, 2),
            "hands_per_frame": hands / count}


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="benchmarks/soak.py", description=__doc__.split("\n\n")[0])
    options.add_model(parser)
    options.add_folders(parser)
    options.add_provider(parser, fp16=False)
    options.add_detection(parser, tracking=False)
    parser.add_argument("--source", default="demo", help="'demo' (default), a video, an image or a folder")
    parser.add_argument("--frames", type=options.at_least_one, default=10000, help="frames per mode (default 10000)")
    parser.add_argument("--every", type=options.at_least_one, default=1000, help="frames between RSS samples")
    parser.add_argument("--json", default=None, help="also write the report here")
    return parser.parse_args(argv)


@run_cli
def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.every > args.frames:
        raise InputError(f"--every {args.every} is more than --frames {args.frames}: no sample would be taken")
    check_writable("--json", args.json)
    with open_source(args.source, demo_frames=CACHED_FRAMES) as source:
        frames = list(itertools.islice(source, CACHED_FRAMES))
    if not frames:
        raise InputError(f"source {args.source} gave no frames")
    folder = args.exports if args.model == "fasthand" else args.peer_models
    report = {"model": args.model, "source": args.source, "distinct_frames": len(frames), "modes": {}}
    for mode, tracking in (("tracking", True), ("detect-every-frame", False)):
        pipeline = make_pipeline(args.model, folder, provider=args.provider, max_hands=args.max_hands,
                                 detection_threshold=args.detection_threshold, allow_fallback=args.allow_fallback,
                                 tracking=tracking, refine=args.refine, frame_probe=args.frame_probe)
        report["modes"][mode] = result = soak(pipeline, frames, args.frames, args.every, mode)
        print(f"{mode}: RSS {result['samples'][0][1]:.0f} -> {result['samples'][-1][1]:.0f} MiB over "
              f"{args.frames} frames ({result['growth_percent']:+.2f}%), {result['hands_per_frame']:.2f} hands/frame")
    if args.json:
        write_json(args.json, report, f"--json {args.json}")
        print(f"written: {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
