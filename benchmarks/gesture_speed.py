"""Cost per hand of gesture recognition: features (runtime/gesture_features.py) plus the
classifier, as the numpy model file the runtime ships (runtime/gesture_model.py) and as the
same MLP in an ONNX graph on onnxruntime's CPU provider (one thread), for 1 and 2 hands.

    python benchmarks/gesture_speed.py [--model runtime/gesture_models/commands.npz] [--runs 5000] [--json out.json]

Prints the median microseconds per hand of each part and the machine's load average, which
says how contended the cores were (the machine may be shared: quote medians). Without a
model file the shapes of the default MLP (64, 64 hidden, 9 classes) with random weights are
timed: cost does not depend on the weights. Needs only the runtime's packages and onnx.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make the repository's packages importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from runtime.errors import interruptible_imports, run_cli

with interruptible_imports(__name__):
    import numpy as np
    import onnx
    import onnxruntime as ort
    from onnx import TensorProto, helper, numpy_helper

    from runtime.gesture_features import FEATURE_SIZE, hand_features
    from runtime.gesture_model import GestureModel
    from runtime.json_report import write_json

DEFAULT_SIZES = (64, 64)
DEFAULT_CLASSES = 9


def random_model(seed: int = 0) -> GestureModel:
    """A GestureModel of the default shapes with random weights."""
    rng = np.random.default_rng(seed)
    sizes = (FEATURE_SIZE, *DEFAULT_SIZES, DEFAULT_CLASSES)
    weights = [rng.normal(0, 0.1, (a, b)).astype(np.float32) for a, b in zip(sizes[:-1], sizes[1:])]
    biases = [np.zeros(b, np.float32) for b in sizes[1:]]
    return GestureModel(weights, biases, tuple(str(i) for i in range(DEFAULT_CLASSES)), "random")


def onnx_session(model: GestureModel) -> ort.InferenceSession:
    """An onnxruntime CPU session (1 thread) of the model's MLP: MatMul, Add, Relu ..., Softmax."""
    nodes, inits, current = [], [], "features"
    for index, (weight, bias) in enumerate(zip(model.weights, model.biases)):
        inits += [numpy_helper.from_array(weight, f"w{index}"), numpy_helper.from_array(bias, f"b{index}")]
        nodes += [helper.make_node("MatMul", [current, f"w{index}"], [f"m{index}"]),
                  helper.make_node("Add", [f"m{index}", f"b{index}"], [f"a{index}"])]
        current = f"a{index}"
        if index < len(model.weights) - 1:
            nodes.append(helper.make_node("Relu", [current], [f"r{index}"]))
            current = f"r{index}"
    nodes.append(helper.make_node("Softmax", [current], ["probabilities"], axis=1))
    graph = helper.make_graph(nodes, "gestures", [helper.make_tensor_value_info("features", TensorProto.FLOAT,
                                                                              ["hands", FEATURE_SIZE])],
                              [helper.make_tensor_value_info("probabilities", TensorProto.FLOAT,
                                                             ["hands", len(model.classes)])], inits)
    proto = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    onnx.checker.check_model(proto)
    options = ort.SessionOptions()
    options.intra_op_num_threads, options.inter_op_num_threads = 1, 1
    return ort.InferenceSession(proto.SerializeToString(), options, providers=["CPUExecutionProvider"])


def median_us(work, runs: int, per: int) -> float:
    """Median microseconds of work() over runs calls, divided by per (the hands per call)."""
    for _ in range(min(runs, 100)):
        work()
    times = np.empty(runs)
    for i in range(runs):
        start = time.perf_counter()
        work()
        times[i] = time.perf_counter() - start
    return float(np.median(times)) * 1e6 / per


def measure(model: GestureModel, runs: int) -> dict:
    """{hands: {"features_us", "numpy_us", "onnx_us"}} per hand, for 1 and 2 hands."""
    rng = np.random.default_rng(1)
    session = onnx_session(model)
    figures = {}
    for hands in (1, 2):
        landmarks = [rng.uniform(0, 640, (21, 3)).astype(np.float32) for _ in range(hands)]
        features = np.stack([hand_features(points, "Right") for points in landmarks])
        figures[hands] = {
            "features_us": median_us(lambda: [hand_features(points, "Right") for points in landmarks], runs, hands),
            "numpy_us": median_us(lambda: model.probabilities(features), runs, hands),
            "onnx_us": median_us(lambda: session.run(None, {"features": features}), runs, hands)}
    return figures


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", type=Path, default=None, help="a gesture model file (default: random weights)")
    parser.add_argument("--runs", type=int, default=5000, help="timed calls per figure (default 5000)")
    parser.add_argument("--json", type=Path, default=None, help="also write the figures as JSON here")
    return parser.parse_args(argv)


@run_cli
def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    model = GestureModel.load(args.model) if args.model else random_model()
    figures = measure(model, args.runs)
    load = os.getloadavg()
    print(f"model: {args.model or 'random weights'} ({len(model.classes)} classes); load average "
          f"{load[0]:.1f} on {os.cpu_count()} cores")
    for hands, row in figures.items():
        print(f"{hands} hand(s): features {row['features_us']:.1f} us, numpy MLP {row['numpy_us']:.1f} us, "
              f"onnxruntime MLP {row['onnx_us']:.1f} us per hand; total with numpy "
              f"{row['features_us'] + row['numpy_us']:.1f} us")
    if args.json:
        write_json(args.json, {"load_average_1min": load[0], "cores": os.cpu_count(), "per_hand_us": figures},
                   f"--json {args.json}", indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
