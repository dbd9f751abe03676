"""PyTorch -> ONNX conversion of one network: fixed shapes, one self-contained file.

Uses the torch.export-based exporter (``torch.onnx.export(..., dynamo=True)``, the
default of torch >= 2.9; the TorchScript exporter is deprecated). It folds BatchNorm
into the convolutions and leaves a clean graph of Conv / Relu / Add / ... nodes.
"""

from __future__ import annotations

import contextlib
import io
import logging
import warnings
from pathlib import Path

import onnx
import torch
from torch import nn

from models import conventions
from models.atomic_file import write_atomically
from runtime.errors import WorkFailed

OPSET = 18
"""ONNX opset of the exported files (the contract asks for 17 or newer)."""


NOISY_LOGGERS = ("torch.onnx", "torch.export", "torch.__trace", "torch._dynamo", "torch.fx")
"""Loggers the exporter floods with INFO/DEBUG records (slow when a handler listens, e.g. pytest)."""


@contextlib.contextmanager
def quiet_loggers(level: int = logging.ERROR):
    """Raise NOISY_LOGGERS to ``level`` for the duration of the block, then restore them."""
    loggers = [logging.getLogger(name) for name in NOISY_LOGGERS]
    saved = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(level)
    try:
        yield
    finally:
        for logger, old in zip(loggers, saved):
            logger.setLevel(old)


class ConversionError(WorkFailed, RuntimeError):
    """torch.onnx could not convert the network."""


def to_onnx_proto(model: nn.Module, output_names: tuple[str, ...], opset: int = OPSET,
                  example: torch.Tensor | None = None) -> onnx.ModelProto:
    """Export ``model`` (eval mode, one input named ``image``) to a ModelProto.

    example: an input of the shape and dtype the file takes; None: (1, 3, S, S) float32,
    the contract's input. The exporter's console chatter is captured; on failure it is
    part of the ConversionError raised.
    """
    model = model.eval()
    if example is None:
        example = torch.zeros(1, 3, conventions.INPUT_SIZE, conventions.INPUT_SIZE)
    chatter = io.StringIO()
    try:
        with contextlib.redirect_stdout(chatter), warnings.catch_warnings(), quiet_loggers():
            warnings.simplefilter("ignore")
            program = torch.onnx.export(model, (example,), dynamo=True, opset_version=opset,
                                        input_names=[conventions.INPUT_NAME],
                                        output_names=list(output_names), optimize=True)
    except Exception as exc:
        raise ConversionError(f"ONNX export of {type(model).__name__} failed: {exc}\n"
                           f"{chatter.getvalue()}") from exc
    return program.model_proto


def set_metadata(proto: onnx.ModelProto, props: dict[str, str]) -> None:
    """Replace the proto's metadata_props with ``props`` (string keys and values)."""
    del proto.metadata_props[:]
    for key, value in props.items():
        entry = proto.metadata_props.add()
        entry.key, entry.value = key, value


def save_single_file(proto: onnx.ModelProto, path: Path) -> int:
    """Check ``proto`` with onnx.checker and write it to ``path`` as one file (weights
    inside, no external data), atomically. Returns the file size in bytes."""
    onnx.checker.check_model(proto, full_check=True)
    data = proto.SerializeToString()
    return write_atomically(path, lambda handle: handle.write(data)).stat().st_size
