"""``python -m export --out exports``: write fasthand_detector.onnx and fasthand_landmarks.onnx.

Exit codes: 0 success, 1 the export itself failed (parity or converter), 2 bad input
(missing/corrupt/mismatched checkpoint, unwritable output folder, missing photo folder).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from runtime.errors import InputError, interruptible_imports, run_cli

with interruptible_imports(__name__):
    from export.exporter import ExportSettings, export_all, report_table, reports_as_dicts
    from export.sample_images import DEFAULT_PHOTO_DIR
    from models.checkpoint import WEIGHTS_DIR
    from models.registry import KINDS
    from runtime.json_report import write_json
    from runtime.model_info import exported_files
    from runtime.output_paths import check_outputs


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="python -m export", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("exports"), help="output folder (default: exports)")
    parser.add_argument("--landmarks-weights", type=Path, help="landmark checkpoint (default: newest in --weights-dir)")
    parser.add_argument("--detector-weights", type=Path, help="detector checkpoint (default: newest in --weights-dir)")
    parser.add_argument("--weights-dir", type=Path, default=WEIGHTS_DIR, help="folder of checkpoints (default: models/weights)")
    parser.add_argument("--parity-images", type=Path, default=None,
                        help=f"folder of real photos for the parity check (default: {DEFAULT_PHOTO_DIR} if present)")
    parser.add_argument("--parity-count", type=int, default=4, help="parity inputs per model (default: 4)")
    parser.add_argument("--only", choices=KINDS, help="export only this network")
    parser.add_argument("--int8", action="store_true",
                        help="also write int8 (static QDQ) versions fasthand_*_int8.onnx with a drift report")
    parser.add_argument("--json", type=Path, help="also write the report as JSON to this file")
    return parser.parse_args(argv)


def check_writable(folder: Path) -> None:
    """Raise InputError unless ``folder`` can be created and written to."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise InputError(f"cannot write to output folder {folder} ({exc.strerror or exc}); "
                       f"choose another --out") from exc


def settings_from(args: argparse.Namespace) -> ExportSettings:
    """ExportSettings from parsed arguments; raises InputError for unusable paths."""
    check_writable(args.out)
    if args.parity_images is not None and not args.parity_images.is_dir():
        raise InputError(f"--parity-images {args.parity_images} is not a folder")
    if args.weights_dir != WEIGHTS_DIR and not args.weights_dir.is_dir():
        raise InputError(f"--weights-dir {args.weights_dir} is not a folder")
    if args.parity_count < 1:
        raise InputError("--parity-count must be at least 1")
    weights = {}
    for kind, path in (("landmarks", args.landmarks_weights), ("detector", args.detector_weights)):
        if path is not None:
            weights[kind] = path
    return ExportSettings(out=args.out, weights=weights, weights_dir=args.weights_dir,
                          photo_dir=args.parity_images or DEFAULT_PHOTO_DIR,
                          parity_count=args.parity_count, int8=args.int8)


@run_cli
def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    check_outputs({"--landmarks-weights": args.landmarks_weights, "--detector-weights": args.detector_weights},
                  {"--json": args.json, **exported_files("--out", args.out)})
    settings = settings_from(args)
    kinds = (args.only,) if args.only else ("detector", "landmarks")
    reports = export_all(settings, kinds)
    print(report_table(reports))
    if args.json:
        write_json(args.json, reports_as_dicts(reports), f"--json {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
