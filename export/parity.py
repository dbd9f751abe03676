"""Does the ONNX file compute what the PyTorch network computes? (onnxruntime, CPU provider)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import onnxruntime as ort
import torch
from torch import nn

from runtime.errors import WorkFailed

PARITY_TOLERANCE = 1e-4
"""Largest allowed absolute difference between PyTorch and onnxruntime outputs."""


class ParityError(WorkFailed, RuntimeError):
    """The exported graph's outputs differ from PyTorch's by more than the tolerance."""


def cpu_session(path: Path, threads: int = 2) -> ort.InferenceSession:
    """onnxruntime session of ``path`` on the CPU provider with ``threads`` intra-op threads."""
    options = ort.SessionOptions()
    options.intra_op_num_threads = threads
    options.inter_op_num_threads = 1
    # No busy-waiting between runs: checks interleave with PyTorch on a shared CPU.
    options.add_session_config_entry("session.intra_op.allow_spinning", "0")
    session = ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
    if session.get_providers()[0] != "CPUExecutionProvider":
        raise RuntimeError(f"onnxruntime runs {path} on {session.get_providers()}, expected CPU")
    return session


def max_abs_difference(model: nn.Module, path: Path, inputs: list[np.ndarray]) -> float:
    """Largest |PyTorch - onnxruntime| over all outputs and inputs.

    inputs: float32 arrays (1, 3, S, S). Outputs are matched by position.
    """
    session = cpu_session(path)
    name = session.get_inputs()[0].name
    worst = 0.0
    model = model.eval()
    for x in inputs:
        with torch.no_grad():
            expected = model(torch.from_numpy(x))
        expected = expected if isinstance(expected, (tuple, list)) else (expected,)
        got = session.run(None, {name: x})
        if len(got) != len(expected):
            raise ParityError(f"{path.name} has {len(got)} outputs, PyTorch gives {len(expected)}")
        for e, g in zip(expected, got):
            if tuple(e.shape) != g.shape:
                raise ParityError(f"{path.name}: output shape {g.shape} != PyTorch {tuple(e.shape)}")
            if not (np.isfinite(g).all() and np.isfinite(e.numpy()).all()):
                raise ParityError(f"{path.name}: the outputs hold NaN or Infinity; the weights are broken")
            worst = max(worst, float(np.max(np.abs(e.numpy() - g))))
    return worst


def check_parity(model: nn.Module, path: Path, inputs: list[np.ndarray],
                 tolerance: float = PARITY_TOLERANCE) -> float:
    """max_abs_difference, raising ParityError when it exceeds ``tolerance``."""
    worst = max_abs_difference(model, path, inputs)
    if not worst <= tolerance:
        raise ParityError(f"{path.name}: onnxruntime differs from PyTorch by {worst:.3g} "
                          f"(> {tolerance:g}); the export is wrong")
    return worst
