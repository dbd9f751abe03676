"""Latency of each exported FastHand ONNX model alone, on onnxruntime's CPU provider.

    python benchmarks/model_speed.py --exports exports --threads 2 --runs 200 [--int8] [--json out.json]

For each file: one session (intra-op threads ``--threads``, inter-op 1, full graph
optimisation), ``--warmup`` untimed runs, then ``--runs`` timed runs of session.run on
one fixed input, the files taking turns run by run (so that other load hits them alike
and their ratios hold); prints median, p90, mean and min wall-clock milliseconds, the
median process CPU milliseconds per run, and the provider that actually ran. Latency does not
depend on the pixel values, so the input is a fixed uniform [0, 1) tensor of the
model's input shape. The machine may be shared: quote medians, and rerun when the
spread (p90 / median) is large; wall time far above CPU time / threads means other
processes took the cores (with --threads 1 the CPU time is the uncontended latency).
Needs only the runtime's packages (numpy, onnxruntime): no torch.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make the repository's packages importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from runtime.errors import InputError, interruptible_imports, run_cli

with interruptible_imports(__name__):
    import numpy as np
    import onnxruntime as ort

    from runtime.json_report import write_json
    from runtime.model_info import DETECTOR_FILE, INT8_FILE_NAMES, LANDMARKS_FILE, TRT_INT8_FILE_NAMES
    from runtime.output_paths import check_outputs

MODEL_FILES = (LANDMARKS_FILE, DETECTOR_FILE)


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--exports", type=Path, default=Path("exports"), help="folder of the .onnx files (default: exports)")
    parser.add_argument("--threads", type=int, default=2, help="onnxruntime intra-op threads (default: 2)")
    parser.add_argument("--runs", type=int, default=200, help="timed runs per model (default: 200)")
    parser.add_argument("--warmup", type=int, default=20, help="untimed runs first (default: 20)")
    parser.add_argument("--no-spin", action="store_true",
                        help="disable onnxruntime's busy-waiting worker threads (helps when other "
                             "processes occupy the cores)")
    parser.add_argument("--int8", action="store_true",
                        help="also time the int8 files fasthand_*_int8.onnx and fasthand_*_int8_trt.onnx "
                             "(written by `python -m export --int8`) on the CPU")
    parser.add_argument("--json", type=Path, help="also write the figures as JSON to this file")
    return parser.parse_args(argv)


class TimedModel:
    """One file's session, its fixed input and the wall / CPU seconds of its timed runs."""

    def __init__(self, path: Path, threads: int, spin: bool, seed: int) -> None:
        options = ort.SessionOptions()
        options.intra_op_num_threads = threads
        options.inter_op_num_threads = 1
        if not spin:
            options.add_session_config_entry("session.intra_op.allow_spinning", "0")
        options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
        self.path, self.threads, self.spin = path, threads, spin
        self.session = ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
        self.input = self.session.get_inputs()[0]
        self.feed = {self.input.name: np.random.default_rng(seed).random(self.input.shape, dtype=np.float32)}
        self.wall: list[float] = []
        self.cpu: list[float] = []

    def run(self, timed: bool) -> None:
        start, start_cpu = time.perf_counter(), time.process_time()
        self.session.run(None, self.feed)
        if timed:
            self.wall.append(time.perf_counter() - start)
            self.cpu.append(time.process_time() - start_cpu)

    def figures(self) -> dict:
        """Latency figures (ms): median, p90, mean, min, plus provider and shape."""
        ms = np.asarray(self.wall) * 1e3
        return {"model": self.path.name, "provider": self.session.get_providers()[0], "threads": self.threads,
                "spin": self.spin, "input_shape": list(self.input.shape), "runs": len(ms),
                "median_ms": float(np.median(ms)), "p90_ms": float(np.percentile(ms, 90)),
                "mean_ms": float(ms.mean()), "min_ms": float(ms.min()),
                "cpu_median_ms": float(np.median(self.cpu) * 1e3)}


def time_models(paths: list[Path], threads: int, runs: int, warmup: int, spin: bool = True, seed: int = 0) -> list[dict]:
    """Latency figures of each file (TimedModel.figures), the files run in turn."""
    models = [TimedModel(path, threads, spin, seed) for path in paths]
    for i in range(warmup + runs):
        for model in models:
            model.run(timed=i >= warmup)
    return [model.figures() for model in models]


@run_cli
def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.threads < 1 or args.runs < 1 or args.warmup < 0:
        raise InputError("--threads and --runs must be at least 1, --warmup at least 0")
    names = list(MODEL_FILES)
    if args.int8:
        names += [*INT8_FILE_NAMES.values(), *TRT_INT8_FILE_NAMES.values()]
    paths = [args.exports / name for name in names]
    check_outputs({str(path): path for path in paths}, {"--json": args.json})
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        hint = "python -m export --int8" if args.int8 else "make export"
        raise InputError(f"missing {', '.join(missing)}; run `{hint}` (or pass --exports DIR)")
    results = time_models(paths, args.threads, args.runs, args.warmup, spin=not args.no_spin)
    for r in results:
        spin = "" if r["spin"] else " no-spin"
        print(f"{r['model']:30s} {r['provider']}  threads={r['threads']}{spin}  median {r['median_ms']:.2f} ms  "
              f"p90 {r['p90_ms']:.2f} ms  mean {r['mean_ms']:.2f} ms  min {r['min_ms']:.2f} ms  "
              f"cpu {r['cpu_median_ms']:.2f} ms  ({r['runs']} runs)")
    if args.json:
        write_json(args.json, results, f"--json {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
