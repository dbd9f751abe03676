"""Detector capacity against the speed budget: MobileNetV2-SSD widths side by side.

    python benchmarks/detector_capacity.py --widths 0.5,0.75,1.0 [--json out.json]

For each backbone width (models.detector.DetectorNet(width=...), other settings at their
defaults): parameters, multiply-accumulates, ONNX latency on onnxruntime's CPU provider
(benchmarks/model_speed.py's timing: one fixed input, median of --runs) and training
images/s (benchmarks/train_speed.py's fp32 step, batch 16). Accuracy is the other half of
the choice: train each width on the same budget (python -m training.campaign) and compare
AP@0.5 on held-out real data. The budget is 4 ms for the detector network on this CPU.
Weights are random: latency and training speed do not depend on them.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from runtime.errors import InputError, interruptible_imports, run_cli  # noqa: E402

with interruptible_imports(__name__):
    import torch

    from benchmarks.model_speed import time_models
    from benchmarks.train_speed import step_seconds
    from export.onnx_export import save_single_file, to_onnx_proto
    from models import conventions
    from models.complexity import count_macs, count_parameters
    from models.detector import DetectorNet
    from runtime.json_report import write_json

BUDGET_MS = 4.0
TRAIN_BATCH = 16


def measure_width(width: float, folder: Path, threads: int, runs: int, train_steps: int) -> dict:
    """Figures of one width: parameters, MACs, ONNX median ms, training images/s."""
    torch.manual_seed(0)
    model = DetectorNet(width=width).eval()
    example = torch.zeros(1, 3, conventions.INPUT_SIZE, conventions.INPUT_SIZE)
    path = folder / f"detector_w{width:g}.onnx"
    save_single_file(to_onnx_proto(model, conventions.DETECTOR_OUTPUTS), path)
    (latency,) = time_models([path], threads, runs, warmup=20, spin=False)
    torch.set_num_threads(threads)
    train = model.train().to(memory_format=torch.channels_last)
    batch = torch.rand(TRAIN_BATCH, 3, conventions.INPUT_SIZE, conventions.INPUT_SIZE).contiguous(memory_format=torch.channels_last)
    seconds = statistics.median(step_seconds(train, batch, bf16=False, steps=train_steps)) if train_steps else None
    return {"width": width, "parameters": count_parameters(model), "macs": count_macs(model.eval(), example),
            "onnx_median_ms": latency["median_ms"], "onnx_cpu_median_ms": latency["cpu_median_ms"],
            "onnx_p90_ms": latency["p90_ms"], "within_budget": latency["median_ms"] <= BUDGET_MS,
            "train_images_per_s": round(TRAIN_BATCH / seconds, 2) if seconds else None}


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="benchmarks/detector_capacity.py", description=__doc__.splitlines()[0])
    parser.add_argument("--widths", default="0.5,0.75,1.0", help="comma-separated backbone widths")
    parser.add_argument("--threads", type=int, default=1, help="onnxruntime and torch threads (default 1)")
    parser.add_argument("--runs", type=int, default=200, help="timed ONNX runs per width")
    parser.add_argument("--train-steps", type=int, default=5, help="timed training steps per width (0: skip)")
    parser.add_argument("--json", type=Path, help="also write the figures here")
    return parser.parse_args(argv)


@run_cli
def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        widths = [float(w) for w in args.widths.split(",") if w.strip()]
    except ValueError:
        raise InputError(f"--widths must be comma-separated numbers, got {args.widths!r}") from None
    if not widths or min(widths) <= 0 or args.runs < 1 or args.threads < 1 or args.train_steps < 0:
        raise InputError("--widths must be positive, --runs and --threads at least 1, --train-steps >= 0")
    rows = []
    with tempfile.TemporaryDirectory(prefix="fasthand_capacity_") as scratch:
        for width in widths:
            row = measure_width(width, Path(scratch), args.threads, args.runs, args.train_steps)
            rows.append(row)
            train = "-" if row["train_images_per_s"] is None else f"{row['train_images_per_s']:.1f}"
            print(f"width {width:<5g} {row['parameters'] / 1e6:6.3f} M params {row['macs'] / 1e6:7.1f} M MACs  "
                  f"ONNX {row['onnx_median_ms']:6.2f} ms median (CPU {row['onnx_cpu_median_ms']:.2f})  "
                  f"train {train} img/s  {'within' if row['within_budget'] else 'OVER'} the {BUDGET_MS:g} ms budget",
                  flush=True)
    base = rows[0]
    for row in rows:
        row["ms_over_first"] = round(row["onnx_median_ms"] / base["onnx_median_ms"], 3)
    if args.json:
        write_json(args.json, {"threads": args.threads, "budget_ms": BUDGET_MS, "rows": rows}, f"--json {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
