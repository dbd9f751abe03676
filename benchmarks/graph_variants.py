"""Equivalent graph forms of the shipped networks, timed against the shipped exports.

    python benchmarks/graph_variants.py [--exports exports] [--provider cpu] [--threads 1]
                                        [--clock cpu] [--runs 100] [--kinds landmarks,detector] [--json out.json]

Forms (models/equivalent_forms.py), each exported from the weights the shipped file was
made from (newest in --weights-dir, as ``python -m export`` picks them):

- ``shipped``: the file in --exports, float32 NCHW input, timed together with the
  runtime's input preparation (runtime/tensors.py TensorMaker), since the next form moves
  that work into the graph;
- ``raw-input``: RawImageInput, uint8 HxWx3 BGR in, channel order and normalisation in
  the graph (the caller passes its image buffer as it is);
- ``subpixel-decoder`` (landmarks): the decoder's transposed convolutions as four 2x2
  convolutions and a pixel shuffle each; ``raw+subpixel``: both changes.

Every form is first checked against the shipped file on one image (largest absolute
output difference; a shipped file exported from other weights fails here: re-export it),
then all forms of a network are timed alternately in one process, so that other load
hits them alike. Prints median and p90 ms per call and each form's ratio to ``shipped``.
``--clock cpu`` times the calling thread's CPU (with --threads 1 that is all the work);
the default wall clock is the one for GPU providers.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from runtime.errors import InputError, interruptible_imports, run_cli  # noqa: E402

with interruptible_imports(__name__):
    import numpy as np
    import torch

    from export.exporter import exported_module
    from export.onnx_export import save_single_file, to_onnx_proto
    from export.sample_images import procedural_image
    from models.checkpoint import WEIGHTS_DIR, load_weights, newest_weights
    from models.equivalent_forms import RawImageInput, with_subpixel_decoder
    from runtime.json_report import write_json
    from runtime.model_info import FILE_NAMES
    from runtime.output_paths import check_outputs
    from runtime.session import PROVIDER_NAMES, ForeignModelSession, ModelSession, SessionConfig
    from runtime.tensors import TensorMaker

SAME_OUTPUT_TOLERANCE = 1e-4
"""Largest output difference for a form to count as the same function as the shipped file."""
CLOCKS = {"wall": time.perf_counter, "cpu": time.thread_time}


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--exports", type=Path, default=Path("exports"), help="the shipped .onnx files (default: exports)")
    parser.add_argument("--weights-dir", type=Path, default=WEIGHTS_DIR,
                        help="the weights they were exported from (default: models/weights)")
    parser.add_argument("--kinds", default="landmarks,detector", help="comma-separated networks")
    parser.add_argument("--provider", choices=PROVIDER_NAMES, default="cpu", help="onnxruntime provider (default: cpu)")
    parser.add_argument("--threads", type=int, default=1, help="intra-op threads per session (default: 1)")
    parser.add_argument("--clock", choices=sorted(CLOCKS), default="wall", help="what a call's time is (default: wall)")
    parser.add_argument("--runs", type=int, default=100, help="timed calls per form (default: 100)")
    parser.add_argument("--warmup", type=int, default=10, help="untimed calls per form first (default: 10)")
    parser.add_argument("--json", type=Path, help="also write the figures here")
    args = parser.parse_args(argv)
    unknown = set(args.kinds.split(",")) - set(FILE_NAMES)
    if unknown:
        parser.error(f"--kinds: unknown {sorted(unknown)}; choose from {sorted(FILE_NAMES)}")
    if args.runs < 1 or args.threads < 0 or args.warmup < 0:
        parser.error("--runs must be at least 1, --threads and --warmup at least 0")
    return args


def variant_modules(kind: str, network: torch.nn.Module) -> dict[str, tuple[torch.nn.Module, torch.Tensor | None]]:
    """Form name -> (module to export, its example input; None for the contract's float input)."""
    module, _ = exported_module(kind, network)
    raw = RawImageInput(module)
    forms = {"raw-input": (raw, raw.example)}
    if kind == "landmarks":
        subpixel, _ = exported_module(kind, with_subpixel_decoder(network))
        both = RawImageInput(subpixel)
        forms.update({"subpixel-decoder": (subpixel, None), "raw+subpixel": (both, both.example)})
    return forms


class TimedForm:
    """One form's session and how it is fed: ``call(image)`` runs it on a 256x256x3 uint8 BGR image."""

    def __init__(self, session: ModelSession, prepare) -> None:
        self.session, self.prepare = session, prepare

    def call(self, image: np.ndarray) -> list[np.ndarray]:
        return list(self.session.run(self.prepare(image)).values())


def build_forms(kind: str, args: argparse.Namespace, folder: Path) -> dict[str, TimedForm]:
    """The shipped file and every variant of ``kind``, as TimedForms (variants written to folder)."""
    config = SessionConfig(provider=args.provider, intra_op_threads=args.threads)
    shipped_path = args.exports / FILE_NAMES[kind]
    if not shipped_path.is_file():
        raise InputError(f"missing {shipped_path}; run `make export` (or pass --exports DIR)")
    weights = newest_weights(kind, args.weights_dir)
    if weights is None:
        raise InputError(f"no {kind} weights in {args.weights_dir}: the variants are made from trained weights")
    network, _ = load_weights(weights, expected_kind=kind)
    shipped = ModelSession(shipped_path, config, expected_kind=kind)
    to_tensor = TensorMaker(shipped.info)
    forms = {"shipped": TimedForm(shipped, to_tensor)}
    output_names = exported_module(kind, network)[1]
    for name, (module, example) in variant_modules(kind, network).items():
        path = folder / f"{kind}-{name}.onnx"
        save_single_file(to_onnx_proto(module, output_names, example=example), path)
        prepare = (lambda image: image[None]) if example is not None else to_tensor
        forms[name] = TimedForm(ForeignModelSession(path, config), prepare)
    return forms


def output_difference(forms: dict[str, TimedForm], image: np.ndarray) -> dict[str, float]:
    """Form name -> largest |form - shipped| over all outputs on ``image``."""
    reference = [out.copy() for out in forms["shipped"].call(image)]
    return {name: max(float(np.abs(a - b).max()) for a, b in zip(form.call(image), reference))
            for name, form in forms.items()}


def time_forms(forms: dict[str, TimedForm], image: np.ndarray, runs: int, warmup: int, clock) -> dict[str, list[float]]:
    """Form name -> ms of each of ``runs`` calls, the forms called in turn."""
    for _ in range(warmup):
        for form in forms.values():
            form.call(image)
    times: dict[str, list[float]] = {name: [] for name in forms}
    for _ in range(runs):
        for name, form in forms.items():
            start = clock()
            form.call(image)
            times[name].append((clock() - start) * 1e3)
    return times


def network_rows(kind: str, args: argparse.Namespace, folder: Path) -> list[dict]:
    forms = build_forms(kind, args, folder)
    image = procedural_image(seed=7)
    differences = output_difference(forms, image)
    wrong = {name: d for name, d in differences.items() if not d <= SAME_OUTPUT_TOLERANCE}
    if wrong:
        raise InputError(f"{kind}: forms {wrong} differ from {args.exports / FILE_NAMES[kind]} by more than "
                         f"{SAME_OUTPUT_TOLERANCE:g}; was it exported from {args.weights_dir}'s newest weights? "
                         "Re-export it with `make export`")
    times = time_forms(forms, image, args.runs, args.warmup, CLOCKS[args.clock])
    base = float(np.median(times["shipped"]))
    return [{"network": kind, "form": name, "provider": forms[name].session.provider, "max_abs_difference": differences[name],
             "median_ms": float(np.median(t)), "p90_ms": float(np.percentile(t, 90)),
             "ratio_to_shipped": float(np.median(t)) / base} for name, t in times.items()]


@run_cli
def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    check_outputs({}, {"--json": args.json})
    torch.set_num_threads(1)
    with tempfile.TemporaryDirectory(prefix="fasthand-forms-") as tmp:
        rows = [row for kind in args.kinds.split(",") for row in network_rows(kind, args, Path(tmp))]
    print(f"provider {args.provider}, threads {args.threads}, {args.clock} clock, {args.runs} calls per form, alternating")
    print(f"{'network':10s} {'form':18s} {'median ms':>10s} {'p90 ms':>8s} {'ratio':>6s} {'max diff':>9s}")
    for r in rows:
        print(f"{r['network']:10s} {r['form']:18s} {r['median_ms']:10.3f} {r['p90_ms']:8.3f} "
              f"{r['ratio_to_shipped']:6.3f} {r['max_abs_difference']:9.2e}")
    if args.json:
        write_json(args.json, rows, f"--json {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
