"""FastHand PyTorch networks: the landmark heatmap network and the hand detector.

Public API: ``LandmarkNet``, ``DetectorNet``, ``build_model(kind, **arch)``, and in
models/checkpoint.py ``save_weights`` / ``load_weights`` / ``newest_weights``.
"""

from models.detector import DetectorNet
from models.landmark_net import LandmarkNet
from models.registry import KINDS, build_model

__all__ = ["KINDS", "DetectorNet", "LandmarkNet", "build_model"]
