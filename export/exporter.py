"""Export both FastHand networks: pick weights, convert, label, check and measure each.

``export_all`` is what ``python -m export`` and the test fixture run.
"""

from __future__ import annotations

import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path

import torch
from torch import nn
from tqdm import tqdm

from export.metadata import detector_metadata, landmark_metadata
from export.onnx_export import OPSET, save_single_file, set_metadata, to_onnx_proto
from export.parity import ParityError, check_parity
from export.quantize import INT8_FLAVOURS, agreement, quantize_file
from export.sample_images import DEFAULT_PHOTO_DIR, parity_inputs
from models import conventions
from models.checkpoint import WEIGHTS_DIR, load_weights, newest_weights
from models.complexity import count_macs, count_parameters
from models.landmark_net import LandmarkOutputs
from models.registry import build_model
from runtime.model_info import FILE_NAMES


def exported_module(kind: str, model: nn.Module) -> tuple[nn.Module, tuple[str, ...]]:
    """The module an ONNX file of ``kind`` is traced from, and its output names: the detector
    itself; the landmark network wrapped in models.landmark_net.LandmarkOutputs (heatmaps,
    plus presence and its side output when it has hand heads)."""
    if kind == "landmarks":
        wrapped = LandmarkOutputs(model)
        return wrapped, wrapped.output_names
    return model, conventions.DETECTOR_OUTPUTS


@dataclass
class ExportSettings:
    """What to export and how.

    out: folder that receives the two .onnx files.
    weights: kind -> checkpoint path overriding the newest file of weights_dir.
    weights_dir: folder searched for the newest checkpoint of each kind.
    photo_dir: real photos used as parity inputs (procedural images when absent).
    parity_count: number of parity inputs per model.
    random_seed: torch seed for the random weights used when no checkpoint exists.
    opset: ONNX opset.
    int8: also write the int8 versions (fasthand_*_int8.onnx for onnxruntime's kernels,
    fasthand_*_int8_trt.onnx for TensorRT), see export/quantize.py.
    calibration_count: calibration inputs for int8 (photos disjoint from the parity ones).
    """

    out: Path = Path("exports")
    weights: dict[str, Path] = field(default_factory=dict)
    weights_dir: Path = WEIGHTS_DIR
    photo_dir: Path = DEFAULT_PHOTO_DIR
    parity_count: int = 4
    random_seed: int = 0
    opset: int = OPSET
    int8: bool = False
    calibration_count: int = 16

    def __post_init__(self) -> None:
        self.out, self.weights_dir, self.photo_dir = Path(self.out), Path(self.weights_dir), Path(self.photo_dir)
        self.weights = {kind: Path(path) for kind, path in self.weights.items()}


@dataclass
class ExportReport:
    """Facts about one exported file."""

    kind: str
    path: str
    size_mb: float
    parameters: int
    macs: int
    weights: str
    parity_max_abs: float
    parity_inputs: str
    int8: list[dict] = field(default_factory=list)
    """One entry per int8 file: {"engine", "path", "size_mb", "agreement" (export/quantize.py)}."""


def random_model(kind: str, seed: int) -> nn.Module:
    """The untrained ``kind`` network exported when no checkpoint exists (deterministic in seed)."""
    torch.manual_seed(seed)
    return build_model(kind).eval()


def pick_model(kind: str, settings: ExportSettings) -> tuple[nn.Module, Path | None, dict | None]:
    """The network to export: the given or newest checkpoint of ``kind``, else random weights
    (with a loud warning on stderr). Returns (model, checkpoint path or None, meta or None)."""
    path = settings.weights.get(kind) or newest_weights(kind, settings.weights_dir)
    if path is not None:
        model, meta = load_weights(path, expected_kind=kind)
        return model, Path(path), meta
    bar = "!" * 78
    print(f"{bar}\nWARNING: no {kind} checkpoint in {settings.weights_dir}: exporting RANDOM, "
          f"UNTRAINED {kind} weights.\nThe exported file is marked with `weights_warning`; its "
          f"outputs are meaningless.\n{bar}", file=sys.stderr)
    return random_model(kind, settings.random_seed), None, None


def export_one(kind: str, picked: tuple[nn.Module, Path | None, dict | None],
               settings: ExportSettings) -> ExportReport:
    """Export, label, check (onnx.checker + parity) and measure the ``kind`` network
    ``picked`` = (model, checkpoint or None, meta or None) from pick_model. A file that
    fails the parity check is deleted and ParityError raised."""
    network, checkpoint, meta = picked
    model, output_names = exported_module(kind, network)
    proto = to_onnx_proto(model, output_names, settings.opset)
    if kind == "landmarks":
        props = landmark_metadata(checkpoint, meta, side_output=output_names[2] if len(output_names) > 1 else None)
    else:
        props = detector_metadata(int(network.anchors.shape[0]), checkpoint, meta)
    set_metadata(proto, props)
    path = settings.out / FILE_NAMES[kind]
    size = save_single_file(proto, path)
    inputs, source = parity_inputs(kind, settings.parity_count, settings.photo_dir)
    try:
        worst = check_parity(model, path, inputs)
    except ParityError:
        path.unlink(missing_ok=True)  # never leave a file that computes something else
        raise
    example = torch.zeros(1, 3, conventions.INPUT_SIZE, conventions.INPUT_SIZE)
    report = ExportReport(kind=kind, path=str(path), size_mb=size / 1e6,
                          parameters=count_parameters(model), macs=count_macs(model, example),
                          weights=str(checkpoint) if checkpoint else "random",
                          parity_max_abs=worst, parity_inputs=source)
    if settings.int8:
        calibration, _ = parity_inputs(kind, settings.calibration_count, settings.photo_dir, seed=1, half=1)
        for flavour in INT8_FLAVOURS.values():
            quantized = quantize_file(path, calibration, flavour)
            report.int8.append({"engine": flavour.engine, "path": str(quantized),
                                "size_mb": quantized.stat().st_size / 1e6,
                                "agreement": agreement(path, quantized, inputs)})
    return report


def export_all(settings: ExportSettings, kinds: tuple[str, ...] = ("detector", "landmarks")) -> list[ExportReport]:
    """Export every kind in ``kinds`` into settings.out; returns one report per file.

    All checkpoints are loaded first, so a bad one fails before anything is written.
    """
    picked = {kind: pick_model(kind, settings) for kind in kinds}
    return [export_one(kind, picked[kind], settings)
            for kind in tqdm(kinds, desc="export", unit="model", disable=None)]


def report_table(reports: list[ExportReport]) -> str:
    """Human-readable summary of the reports, one line per file."""
    lines = []
    for r in reports:
        lines.append(f"{r.kind:9s} {r.path}  {r.size_mb:.2f} MB  {r.parameters / 1e6:.3f} M params  "
                     f"{r.macs / 1e6:.1f} M MACs  weights={r.weights}  parity max|diff|="
                     f"{r.parity_max_abs:.2e} on {r.parity_inputs}")
        for entry in r.int8:
            drift = ", ".join(f"{k}={v:.3g}" for k, v in entry["agreement"].items())
            lines.append(f"{'':9s} {entry['path']}  {entry['size_mb']:.2f} MB  int8 ({entry['engine']}) vs fp32: {drift}")
    return "\n".join(lines)


def reports_as_dicts(reports: list[ExportReport]) -> list[dict]:
    """The reports as JSON-serialisable dicts."""
    return [asdict(r) for r in reports]
