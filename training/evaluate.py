"""Measure exported FastHand models on labelled data: ``python -m training.evaluate``.

    python -m training.evaluate --model-file exports/fasthand_landmarks.onnx --data labels:../shared/data/real_val
    python -m training.evaluate --exports exports --data rhd:/data/RHD_published_v2:evaluation --out out/eval/rhd
    python -m training.evaluate --model-file runs/lm/landmarks.pt --data SPEC   (exported to a temp ONNX first)

Models run through the runtime (onnxruntime), so the ONNX file is what is measured. A
landmark model runs on each labelled hand's ground-truth box; a detector (``--model-file`` of
kind detector, ``--detector``, or ``--exports DIR`` with both files) also runs on every
frame; with both, FastHand's runtime pipeline runs on every frame too, at the calibrated
thresholds in its files (training/evaluation/full_pipeline.py). ``--data`` takes dataset
specs (training/datasets/registry.py); several are concatenated, each sample counted once.

Writes OUT/report.json (the paper's SSE, root-relative EPE and PCK@0.2 normalised by the
image size; PCK@0.2 normalised by the ground-truth box; AUC of PCK over 0..30 px; EPE in
pixels; per-keypoint PCK; detector AP@0.5, recall and false positives at --detection-threshold;
the full pipeline's hands found and PCK, misses counted as wrong; sample counts) and
OUT/pck_curve.png. The library is training/evaluation/.
Exit codes: 0 done, 1 a checkpoint failed to export, 2 bad input (missing model, unknown or
empty dataset).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from runtime.errors import InputError, interruptible_imports, run_cli

with interruptible_imports(__name__):
    from runtime import options
    from runtime.output_paths import check_outputs
    from runtime.model_info import DETECTOR_FILE, LANDMARKS_FILE, exported_files
    from training.evaluation.data import spec_parser
    from training.evaluation.model_files import ModelNames, resolve_models
    from training.evaluation.report import CURVE_NAME, REPORT_NAME
    from training.evaluation.run import EvalConfig, evaluate


def summary(report: dict) -> dict:
    """The headline figures of a report (what the CLI prints)."""
    lines = {"samples": report["samples"]}
    if "landmarks" in report:
        lines["landmarks"] = {k: v for k, v in report["landmarks"].items()
                              if k in ("paper", "by_view", "by_direction") or not isinstance(v, (dict, list))}
    for section in ("detector", "pipeline"):
        if section in report:
            lines[section] = report[section]
    return lines


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = spec_parser("python -m training.evaluate", __doc__.splitlines()[0])
    parser.add_argument("--model-file", type=Path,
                        help="an exported .onnx file (landmarks or detector) or a .pt checkpoint")
    parser.add_argument("--landmarks", type=Path, help="landmark model: exported .onnx file or .pt checkpoint")
    parser.add_argument("--detector", type=Path, help="detector model: exported .onnx file or .pt checkpoint")
    parser.add_argument("--exports", type=Path, help=f"folder with {DETECTOR_FILE} and {LANDMARKS_FILE}")
    parser.add_argument("--data", action="append", default=[], metavar="SPEC", help="dataset spec (repeatable)")
    parser.add_argument("--out", type=Path, default=Path("out/eval"), help="report folder (default: out/eval)")
    options.add_provider(parser, fallback=False, fp16=False)
    parser.add_argument("--limit", type=int, default=0, help="evaluate the first N samples of each dataset (0 = all)")
    parser.add_argument("--detection-threshold", "--score-threshold", type=options.unit_interval, default=0.5,
                        help="detector score for the recall and false-positive figures (default 0.5; the "
                             "pipeline figure keeps the calibrated threshold of its detector file)")
    return parser.parse_args(argv)


@run_cli
def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    names = ModelNames(model=args.model_file, landmarks=args.landmarks, detector=args.detector, models=args.exports)
    if args.limit < 0:
        raise InputError("--limit must be >= 0")
    check_outputs({"--model-file": args.model_file, "--landmarks": args.landmarks, "--detector": args.detector,
                   **exported_files("--exports", args.exports)}, {"--out report": args.out / REPORT_NAME, "--out curve": args.out / CURVE_NAME})
    with tempfile.TemporaryDirectory(prefix="fasthand_eval_") as scratch:
        config = EvalConfig(models=resolve_models(names, Path(scratch)), data=args.data, out=args.out,
                            provider=args.provider, limit=args.limit, score_threshold=args.detection_threshold)
        report = evaluate(config)
    print(json.dumps(summary(report), indent=2))
    dropped = report.get("landmarks", {}).get("non_finite_predictions")
    if dropped:
        print(f"warning: {dropped} landmark predictions held NaN or Infinity and count as wrong", file=sys.stderr)
    print(f"wrote {args.out / REPORT_NAME}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
