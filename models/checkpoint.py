"""Shipped-weights format of FastHand networks: save, load and find the newest file.

A weights file is a ``torch.save`` of the dict::

    {"format": "fasthand-weights-v1",
     "kind": "landmarks" | "detector",
     "arch": {constructor kwargs of the network},
     "state_dict": {name: tensor}   # floating tensors stored as float16
     "meta": {how the weights were made: data, steps, metrics, command, ...}}

Every failure to use a file raises CheckpointError with a message that says what was
wrong and what to do.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import torch
from torch import nn

from models.atomic_file import write_atomically
from models.registry import KINDS, MODEL_CLASSES, build_model
from runtime.errors import InputError

FORMAT = "fasthand-weights-v1"
WEIGHTS_DIR = Path(__file__).resolve().parent / "weights"
"""Default folder of shipped weights (models/weights/)."""
TRAINING_STATE_NAME = "checkpoint.pt"
"""File name of a training run's resume state (training/loops/state.py), which is not a weights file."""


class CheckpointError(InputError, RuntimeError):
    """A weights file is missing, unreadable, or does not match what was asked for."""


def _half_state_dict(model: nn.Module) -> dict[str, torch.Tensor]:
    """The model's state_dict with floating tensors as float16 (others unchanged), on CPU."""
    return {name: (t.detach().to("cpu", torch.float16) if t.is_floating_point() else t.detach().cpu())
            for name, t in model.state_dict().items()}


def save_weights(path: str | os.PathLike, model: nn.Module, kind: str, meta: dict) -> Path:
    """Write ``model``'s weights as a fasthand-weights-v1 file at ``path``, atomically.

    model must be an instance of the class of ``kind`` and carry ``model.arch``; meta is
    a dict of plain Python values. Returns the written path. Parent folders are created.
    """
    if kind not in MODEL_CLASSES:
        raise ValueError(f"unknown model kind {kind!r}; expected one of {', '.join(KINDS)}")
    if not isinstance(model, MODEL_CLASSES[kind]):
        raise TypeError(f"a {kind} checkpoint needs a {MODEL_CLASSES[kind].__name__}, "
                        f"got {type(model).__name__}")
    payload = {"format": FORMAT, "kind": kind, "arch": dict(model.arch),
               "state_dict": _half_state_dict(model), "meta": dict(meta)}
    return write_atomically(path, lambda handle: torch.save(payload, handle))


def resume_state_message(path: Path) -> str:
    """What to say when a training run's resume state is given where weights belong."""
    return (f"{path} is a training run's resume state, not a weights file: give the run's <network>.pt or "
            f"<network>-best.pt beside it, or shipped weights from {WEIGHTS_DIR}")


def read_checkpoint(path: str | os.PathLike, mmap: bool = False) -> dict:
    """The raw checkpoint dict of a fasthand-weights-v1 file (tensors not converted).

    Raises CheckpointError for a missing, truncated/corrupt or non-FastHand file.
    """
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"weights file {path} does not exist or is not a file; check the path, or train/"
                              f"download weights into {WEIGHTS_DIR}")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True, mmap=mmap)
    except Exception as exc:  # torch raises several types for damaged files
        if path.name == TRAINING_STATE_NAME:
            raise CheckpointError(resume_state_message(path)) from None
        raise CheckpointError(f"weights file {path} is truncated or corrupt ({type(exc).__name__}: "
                              f"{str(exc).splitlines()[0] if str(exc) else 'no detail'}); "
                              f"re-copy or re-save it") from exc
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        if path.name == TRAINING_STATE_NAME or (isinstance(payload, dict) and "optimizer" in payload):
            raise CheckpointError(resume_state_message(path))
        raise CheckpointError(f"{path} is not a {FORMAT} weights file; save weights with "
                              f"models.checkpoint.save_weights")
    missing = [key for key in ("kind", "arch", "state_dict", "meta") if key not in payload]
    if missing:
        raise CheckpointError(f"{path} lacks the entries {missing}; re-save it with save_weights")
    return payload


def load_weights(path: str | os.PathLike, expected_kind: str | None = None) -> tuple[nn.Module, dict]:
    """Build the network stored at ``path`` and load its weights (as float32).

    expected_kind: "landmarks" or "detector" to refuse a checkpoint of the other kind.
    Returns (model in eval mode, meta dict). Raises CheckpointError when the file is
    missing, corrupt, of another kind, or its weights do not fit its architecture.
    """
    payload = read_checkpoint(path)
    kind = payload["kind"]
    if expected_kind is not None and kind != expected_kind:
        raise CheckpointError(f"{path} holds {kind!r} weights, but {expected_kind!r} weights were "
                              f"asked for; pass the {expected_kind} checkpoint instead")
    if kind not in MODEL_CLASSES:
        raise CheckpointError(f"{path} holds weights of unknown kind {kind!r}; expected one of "
                              f"{', '.join(KINDS)}")
    try:
        model = build_model(kind, **payload["arch"])
    except (TypeError, ValueError) as exc:
        raise CheckpointError(f"{path} declares an architecture this code cannot build ({exc}); "
                              f"it was saved by another version of models/") from exc
    state = {name: (t.float() if t.is_floating_point() else t)
             for name, t in payload["state_dict"].items()}
    try:
        model.load_state_dict(state, strict=True)
    except RuntimeError as exc:
        first = str(exc).splitlines()[0]
        raise CheckpointError(f"{path}: its weights do not fit the {kind} architecture of this code "
                              f"({first} ...); it is a checkpoint of another architecture") from exc
    broken = [name for name, tensor in model.state_dict().items()
              if tensor.is_floating_point() and not bool(torch.isfinite(tensor).all())]
    if broken:
        raise CheckpointError(f"{path}: weights {', '.join(broken[:3])}{' ...' if len(broken) > 3 else ''} hold NaN "
                              "or Infinity (the training diverged); use other weights")
    return model.eval(), dict(payload["meta"])


def newest_weights(kind: str, folder: str | os.PathLike = WEIGHTS_DIR) -> Path | None:
    """Most recently modified ``*.pt`` file of ``kind`` in ``folder``, or None if there is none.

    The kind is read from each file; unreadable files are skipped with a warning.
    """
    folder = Path(folder)
    if not folder.is_dir():
        return None
    candidates = sorted(folder.glob("*.pt"), key=lambda p: p.stat().st_mtime, reverse=True)
    for candidate in candidates:
        try:
            if read_checkpoint(candidate, mmap=True)["kind"] == kind:
                return candidate
        except CheckpointError as exc:
            warnings.warn(f"skipping unusable weights file: {exc}", stacklevel=2)
    return None
