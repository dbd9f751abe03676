"""Optional int8 versions of the exported files (``python -m export --int8``).

Static post-training quantisation with onnxruntime.quantization: QDQ format, per-channel
int8 weights, activations calibrated on real photo crops (the parity inputs). Two files
per float file, one per engine (runtime/model_info.py INT8_SUFFIXES):

- ``cpu`` (fasthand_*_int8.onnx): asymmetric uint8 activations, what onnxruntime's own
  int8 kernels run fastest on;
- ``tensorrt`` (fasthand_*_int8_trt.onnx): symmetric int8 activations and weights (every
  zero point 0), the only int8 form TensorRT accepts; TensorRT builds its int8 engine from
  these Q/DQ scales (explicit quantization), no calibration table needed.

Each int8 file keeps the fp32 file's metadata and adds a ``quantization`` entry; they are
extras, the runtime's default files stay fp32. ``agreement`` measures how far the int8
outputs drift from the fp32 ones on held-out inputs.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import onnx
from onnx import numpy_helper
from onnxruntime.quantization import CalibrationDataReader, QuantFormat, QuantType, quantize_static

from export.onnx_export import save_single_file, set_metadata
from export.parity import cpu_session
from runtime.model_info import INT8_SUFFIXES


@dataclass(frozen=True)
class Int8Flavour:
    """How the int8 file for one engine is quantized.

    engine: "cpu" or "tensorrt" (a key of INT8_SUFFIXES). activation_type: onnxruntime's
    QuantType of the activations; symmetric: activations quantized around 0 (zero points 0);
    quantize_bias: biases as int32 behind a DequantizeLinear (onnxruntime's kernels fuse
    them) rather than left in float (TensorRT dequantizes int8 only). note: the file's
    ``quantization`` metadata, with {count} calibration inputs. Every flavour leaves the
    first convolution (the one on the image) in float: quantizing it cost most of the
    accuracy int8 loses (docs/speed.md, "INT8 on this CPU").
    """

    engine: str
    activation_type: QuantType
    symmetric: bool
    quantize_bias: bool
    note: str

    @property
    def suffix(self) -> str:
        return INT8_SUFFIXES[self.engine]


INT8_FLAVOURS = {
    "cpu": Int8Flavour("cpu", QuantType.QUInt8, False, True,
                       "int8 static QDQ (per-channel int8 weights, uint8 activations, first convolution in float), "
                       "calibrated on {count} real crops"),
    "tensorrt": Int8Flavour("tensorrt", QuantType.QInt8, True, False,
                            "int8 static QDQ for TensorRT (per-channel symmetric int8 weights, symmetric int8 "
                            "activations, float biases, first convolution in float), calibrated on {count} real crops"),
}


class _Calibration(CalibrationDataReader):
    """Feeds the calibration inputs (float32 (1, 3, S, S) arrays) one by one."""

    def __init__(self, name: str, inputs: list[np.ndarray]) -> None:
        self._feeds = iter([{name: x} for x in inputs])

    def get_next(self) -> dict | None:
        return next(self._feeds, None)


def int8_path(fp32_path: Path, flavour: Int8Flavour = INT8_FLAVOURS["cpu"]) -> Path:
    """fasthand_x.onnx -> fasthand_x_int8.onnx (cpu) or fasthand_x_int8_trt.onnx (tensorrt), same folder."""
    return fp32_path.with_name(f"{fp32_path.stem}{flavour.suffix}{fp32_path.suffix}")


def nonzero_zero_points(proto: onnx.ModelProto) -> list[str]:
    """Names of the QuantizeLinear / DequantizeLinear zero points of ``proto`` that are not all 0
    (TensorRT refuses such a file)."""
    constants = {t.name: numpy_helper.to_array(t) for t in proto.graph.initializer}
    names = {node.input[2] for node in proto.graph.node
             if node.op_type in ("QuantizeLinear", "DequantizeLinear") and len(node.input) > 2}
    return sorted(name for name in names if name in constants and np.any(constants[name] != 0))


def first_convolution(proto: onnx.ModelProto) -> str:
    """Name of the first Conv node of ``proto`` (nodes are in topological order: the one on the input)."""
    return next(node.name for node in proto.graph.node if node.op_type == "Conv")


def quantize_file(fp32_path: Path, calibration: list[np.ndarray], flavour: Int8Flavour = INT8_FLAVOURS["cpu"]) -> Path:
    """Write the ``flavour`` int8 version of ``fp32_path`` next to it; returns its path.
    Raises RuntimeError when a symmetric flavour's file came out with a non-zero zero point."""
    out = int8_path(fp32_path, flavour)
    fp32_proto = onnx.load(str(fp32_path))
    quantize_static(str(fp32_path), str(out), _Calibration(fp32_proto.graph.input[0].name, calibration),
                    quant_format=QuantFormat.QDQ, per_channel=True, nodes_to_exclude=[first_convolution(fp32_proto)],
                    activation_type=flavour.activation_type, weight_type=QuantType.QInt8,
                    extra_options={"ActivationSymmetric": flavour.symmetric, "WeightSymmetric": True,
                                   "QuantizeBias": flavour.quantize_bias})
    props = {p.key: p.value for p in fp32_proto.metadata_props}
    props["quantization"] = flavour.note.format(count=len(calibration))
    proto = onnx.load(str(out))
    asymmetric = nonzero_zero_points(proto) if flavour.symmetric else []
    if asymmetric:
        out.unlink()
        raise RuntimeError(f"{out.name}: zero points {asymmetric[:3]} are not 0, so {flavour.engine} cannot run it")
    set_metadata(proto, props)
    save_single_file(proto, out)
    return out


def agreement(fp32_path: Path, int8_path_: Path, inputs: list[np.ndarray]) -> dict[str, float]:
    """Drift of the int8 model from the fp32 one on ``inputs``.

    Returns {"max_abs": largest |fp32 - int8| over all outputs, "max_abs_relative":
    that divided by the largest |fp32| output, and for heatmaps "peak_shift_px": mean
    distance (heatmap pixels) between the fp32 and int8 peaks}.
    """
    a, b = cpu_session(fp32_path), cpu_session(int8_path_)
    name = a.get_inputs()[0].name
    worst, scale, shifts = 0.0, 0.0, []
    for x in inputs:
        ya, yb = a.run(None, {name: x}), b.run(None, {name: x})
        for p, q in zip(ya, yb):
            worst = max(worst, float(np.abs(p - q).max()))
            scale = max(scale, float(np.abs(p).max()))
        if ya[0].ndim == 4:
            k, w = ya[0].shape[1], ya[0].shape[3]
            pa = ya[0].reshape(k, -1).argmax(1)
            pb = yb[0].reshape(k, -1).argmax(1)
            shifts.append(np.hypot(pa % w - pb % w, pa // w - pb // w).mean())
    result = {"max_abs": worst, "max_abs_relative": worst / max(scale, 1e-12)}
    if shifts:
        result["peak_shift_px"] = float(np.mean(shifts))
    return result
