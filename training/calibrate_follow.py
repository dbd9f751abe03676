"""Calibrate how long FastHand keeps a followed hand on video: ``python -m training.calibrate_follow``.

    python -m training.calibrate_follow --exports exports --clips CLIP [CLIP ...] \\
        [--reference mediapipe --peer-models peer_models] [--write-weights models/weights/landmarks-X.pt]

FastHand follows a hand while its presence reaches follow_confidence, and takes a new
detection only when it reaches tracking_confidence (runtime/tracking.py): a hysteresis.
tracking_confidence is chosen on stills (training/calibrate.py), where every hand is new;
what keeps a hand on video is chosen here. The reference pipeline (the official MediaPipe,
the teacher) runs over each clip once, in tracking mode; FastHand runs over each clip once
per candidate of FOLLOW_GRID below tracking_confidence, and once at tracking_confidence (no
hysteresis). A FastHand hand within OFF_HAND hand sizes of a reference hand is on it (at
most as many per frame as the reference has hands); any other is off (a false hand, or one
that drifted). Per candidate: precision = on / FastHand's hands, recall = on / reference
hands; the candidate of highest F1 is kept (the higher one on ties). Choose on clips that
are not reported on: the campaign uses the training sources' videos, docs/stability.md
reports on held-out ones.

--write-weights adds follow_confidence (and follow_calibrated_on) to meta["operating_point"]
of the landmarks weights, the other values staying; `make export` writes it into the
landmarks file's metadata and the runtime uses it as its default.
Exit codes: 0 done, 2 bad input.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field
from pathlib import Path

from runtime.errors import InputError, interruptible_imports, run_cli

with interruptible_imports(__name__):
    import numpy as np
    from tqdm import tqdm

    from runtime import options
    from runtime.json_report import write_json
    from runtime.pipeline import HandPipeline
    from runtime.pipeline_choice import make_pipeline
    from runtime.sources import read_frames
    from training.evaluation.video_stability import OFF_HAND, nearest_distance

FOLLOW_GRID = (0.01, 0.02, 0.03, 0.05, 0.1, 0.2, 0.3)
"""Candidate follow confidences (those below the file's tracking_confidence are tried)."""
MAX_HANDS = 2


@dataclass
class FollowConfig:
    """exports: FastHand's ONNX folder; clips: video files; reference: the pipeline FastHand's
    hands are compared with (runtime/pipeline_choice.py MODEL_NAMES) in peer_models;
    max_frames: frames read from the start of each clip (0: all); threads: onnxruntime
    intra-op threads per network; write_weights: landmarks weights to store the choice in;
    json: report file."""

    exports: Path = Path("exports")
    clips: list[Path] = field(default_factory=list)
    reference: str = "mediapipe"
    peer_models: Path = Path("peer_models")
    max_frames: int = 240
    threads: int = 1
    write_weights: Path | None = None
    json: Path | None = None


def hand_points(pipeline, frames: list[np.ndarray]) -> list[list[np.ndarray]]:
    """Per frame, the (21, 2) float64 landmarks of each hand the pipeline reports in tracking
    mode over the frames, from a fresh start."""
    pipeline.reset()
    return [[np.asarray(hand.landmarks, dtype=np.float64)[:, :2] for hand in pipeline.process(frame).hands]
            for frame in frames]


def agreement(reported: list[list[np.ndarray]], references: list[list[np.ndarray]]) -> dict:
    """{"on", "off", "reference_hands"}: reported hands on a reference hand (at most as many
    per frame as it has), the other reported hands, and all reference hands."""
    on = off = 0
    for hands, refs in zip(reported, references):
        near = sum(1 for points in hands if refs and nearest_distance(points, refs) <= OFF_HAND)
        on += min(near, len(refs))
        off += len(hands) - min(near, len(refs))
    return {"on": on, "off": off, "reference_hands": sum(len(refs) for refs in references)}


def scores(counts: dict) -> dict:
    """counts of agreement() summed over clips, with precision, recall and F1 (None when undefined)."""
    reported = counts["on"] + counts["off"]
    precision = counts["on"] / reported if reported else None
    recall = counts["on"] / counts["reference_hands"] if counts["reference_hands"] else None
    f1 = (2 * precision * recall / (precision + recall)) if precision and recall else 0.0
    return {**counts, "precision": precision, "recall": recall, "f1": f1}


def candidates(tracking_confidence: float) -> list[float]:
    """FOLLOW_GRID values below tracking_confidence, then tracking_confidence itself."""
    return [c for c in FOLLOW_GRID if c < tracking_confidence] + [tracking_confidence]


def calibrate_follow(config: FollowConfig) -> dict:
    """Run the reference and FastHand at each candidate over the clips; returns the report
    {"chosen": {"follow_confidence", ...scores}, "tried": [...], "tracking_confidence",
    "clips", "reference", "max_frames"}."""
    if not config.clips:
        raise InputError("no clip given: pass --clips VIDEO [VIDEO ...]")
    clips = {str(path): read_frames(str(path), config.max_frames)[0] for path in config.clips}
    folder = config.exports if config.reference == "fasthand" else config.peer_models
    reference = make_pipeline(config.reference, str(folder), max_hands=MAX_HANDS, intra_op_threads=config.threads)
    references = {name: hand_points(reference, frames)
                  for name, frames in tqdm(clips.items(), desc=config.reference, unit="clip", file=sys.stderr)}
    pipeline = HandPipeline(config.exports, max_hands=MAX_HANDS, intra_op_threads=config.threads)
    tracking_confidence = pipeline.tracking_confidence
    tried = []
    for follow in tqdm(candidates(tracking_confidence), desc="follow confidences", unit="value", file=sys.stderr):
        pipeline.tracker.follow_confidence = follow
        per_clip = {name: agreement(hand_points(pipeline, frames), references[name]) for name, frames in clips.items()}
        total = {key: sum(c[key] for c in per_clip.values()) for key in ("on", "off", "reference_hands")}
        tried.append({"follow_confidence": follow, **scores(total), "clips": per_clip})
    best = max(tried, key=lambda t: (t["f1"], t["follow_confidence"]))
    return {"chosen": {k: v for k, v in best.items() if k != "clips"}, "tried": tried,
            "tracking_confidence": tracking_confidence, "reference": config.reference,
            "clips": {name: len(frames) for name, frames in clips.items()}, "max_frames": config.max_frames}


def write_follow_confidence(weights: Path, report: dict) -> Path:
    """Add the chosen follow_confidence (and what it was chosen on) to the landmarks weights'
    operating point; the rest stays. Returns the written path."""
    from models.checkpoint import CheckpointError, load_weights, save_weights

    try:
        model, meta = load_weights(weights, expected_kind="landmarks")
    except CheckpointError as exc:
        raise InputError(f"--write-weights: {exc}") from None
    chosen = report["chosen"]
    meta["operating_point"] = {**(meta.get("operating_point") or {}),
                               "follow_confidence": chosen["follow_confidence"],
                               "follow_calibrated_on": {"clips": report["clips"], "reference": report["reference"],
                                                        "precision": chosen["precision"],
                                                        "recall": chosen["recall"], "f1": chosen["f1"]}}
    return save_weights(weights, model, "landmarks", meta)


def summary_lines(report: dict) -> list[str]:
    """Human-readable lines of a report: one per candidate, the chosen one marked."""
    lines = [f"against {report['reference']} on {len(report['clips'])} clips "
             f"({sum(report['clips'].values())} frames); tracking_confidence {report['tracking_confidence']:.4f}"]
    for t in report["tried"]:
        mark = "  <- chosen" if t["follow_confidence"] == report["chosen"]["follow_confidence"] else ""
        precision = "-" if t["precision"] is None else f"{t['precision']:.3f}"
        recall = "-" if t["recall"] is None else f"{t['recall']:.3f}"
        lines.append(f"follow_confidence {t['follow_confidence']:.4f}: on {t['on']}, off {t['off']} of "
                     f"{t['reference_hands']} reference hands; precision {precision}, recall {recall}, "
                     f"F1 {t['f1']:.3f}{mark}")
    return lines


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m training.calibrate_follow", description=__doc__.splitlines()[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    defaults = FollowConfig()
    options.add_folders(parser)
    parser.add_argument("--clips", type=Path, nargs="+", required=True, help="video files to choose on")
    parser.add_argument("--reference", default=defaults.reference, help="the pipeline FastHand is compared with")
    parser.add_argument("--max-frames", type=int, default=defaults.max_frames,
                        help="frames read from the start of each clip (0: all)")
    parser.add_argument("--threads", type=int, default=defaults.threads, help="onnxruntime threads per network")
    parser.add_argument("--write-weights", type=Path, metavar="LANDMARKS.pt",
                        help="store the chosen follow_confidence in these landmarks weights")
    parser.add_argument("--json", type=Path, help="write the report here")
    return parser


@run_cli
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.max_frames < 0 or args.threads < 0:
        raise InputError("--max-frames and --threads must be 0 or more")
    config = FollowConfig(exports=Path(args.exports), clips=args.clips, reference=args.reference,
                          peer_models=Path(args.peer_models), max_frames=args.max_frames, threads=args.threads,
                          write_weights=args.write_weights, json=args.json)
    if config.write_weights is not None and not config.write_weights.is_file():
        raise InputError(f"--write-weights {config.write_weights} does not exist")
    report = calibrate_follow(config)
    print("\n".join(summary_lines(report)))
    if config.json:
        write_json(config.json, report, f"--json {config.json}")
        print(f"wrote {config.json}", file=sys.stderr)
    if config.write_weights is not None:
        print(f"wrote the follow confidence into {write_follow_confidence(config.write_weights, report)}",
              file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
