"""Network kinds by name: ``build_model("landmarks" | "detector", **arch)``."""

from __future__ import annotations

from torch import nn

from models.detector import DetectorNet
from models.landmark_net import LandmarkNet

MODEL_CLASSES: dict[str, type[nn.Module]] = {
    "landmarks": LandmarkNet,
    "detector": DetectorNet,
}
"""Kind name -> network class; the kind names are those of checkpoints and ONNX metadata."""

KINDS = tuple(MODEL_CLASSES)


def build_model(kind: str, **arch) -> nn.Module:
    """A freshly initialised network of ``kind`` built with constructor kwargs ``arch``.

    Raises ValueError for an unknown kind, TypeError for an argument the class lacks.
    """
    if kind not in MODEL_CLASSES:
        raise ValueError(f"unknown model kind {kind!r}; expected one of {', '.join(KINDS)}")
    return MODEL_CLASSES[kind](**arch)
