"""Optional int8 versions of the exported files (``python -m export --int8``).

Static post-training quantisation with onnxruntime.quantization: QDQ format, per-channel
int8 weights, uint8 activations calibrated on real photo crops (the parity inputs).
The int8 file keeps the fp32 file's metadata and adds a ``quantization`` entry; it is an
extra, the runtime's default files stay fp32. ``agreement`` measures how far the int8
outputs drift from the fp32 ones on held-out inputs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import onnx
from onnxruntime.quantization import CalibrationDataReader, QuantFormat, QuantType, quantize_static

from export.onnx_export import save_single_file, set_metadata
from export.parity import cpu_session

QUANTIZATION_NOTE = "int8 static QDQ (per-channel int8 weights, uint8 activations), calibrated on {count} real crops"


class _Calibration(CalibrationDataReader):
    """Feeds the calibration inputs (float32 (1, 3, S, S) arrays) one by one."""

    def __init__(self, name: str, inputs: list[np.ndarray]) -> None:
        self._feeds = iter([{name: x} for x in inputs])

    def get_next(self) -> dict | None:
        return next(self._feeds, None)


def int8_path(fp32_path: Path) -> Path:
    """fasthand_x.onnx -> fasthand_x_int8.onnx in the same folder."""
    return fp32_path.with_name(f"{fp32_path.stem}_int8{fp32_path.suffix}")


def quantize_file(fp32_path: Path, calibration: list[np.ndarray]) -> Path:
    """Write the int8 version of ``fp32_path`` next to it; returns its path."""
    out = int8_path(fp32_path)
    name = cpu_session(fp32_path).get_inputs()[0].name
    quantize_static(str(fp32_path), str(out), _Calibration(name, calibration),
                    quant_format=QuantFormat.QDQ, per_channel=True,
                    activation_type=QuantType.QUInt8, weight_type=QuantType.QInt8)
    props = {p.key: p.value for p in onnx.load(str(fp32_path), load_external_data=False).metadata_props}
    props["quantization"] = QUANTIZATION_NOTE.format(count=len(calibration))
    proto = onnx.load(str(out))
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
