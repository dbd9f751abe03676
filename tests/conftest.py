"""Shared pytest fixtures.

``exported_models``: both FastHand networks exported once per test session (random
weights, parity-checked on one input each) into a temporary folder; returns that
folder (pathlib.Path) holding fasthand_detector.onnx and fasthand_landmarks.onnx.
``exported_metadata``: their metadata_props as kind -> {key: value}.
``peer_dir``: peer_models/ with the official MediaPipe files (skips without them);
``fetched_peer_dir(name)`` does the same for any peer model set.
"""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def exported_models(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Folder holding fasthand_detector.onnx and fasthand_landmarks.onnx (random weights)."""
    from export.exporter import ExportSettings, export_all

    out = tmp_path_factory.mktemp("exports")
    empty_weights = tmp_path_factory.mktemp("no_weights")
    export_all(ExportSettings(out=out, weights_dir=empty_weights, parity_count=1))
    return out


@pytest.fixture(scope="session")
def exported_metadata(exported_models: Path) -> dict[str, dict[str, str]]:
    """metadata_props of the session's exported files: kind -> {key: value}."""
    import onnx

    metadata = {}
    for kind, name in (("detector", "fasthand_detector.onnx"), ("landmarks", "fasthand_landmarks.onnx")):
        proto = onnx.load(str(exported_models / name), load_external_data=False)
        metadata[kind] = {p.key: p.value for p in proto.metadata_props}
    return metadata


PEER_DIR = Path(__file__).resolve().parent.parent / "peer_models"


def fetched_peer_dir(name: str) -> Path:
    """peer_models/ when it holds the model set called name with the right hashes (and LiteRT
    is installed for .tflite files); skips the calling test otherwise."""
    from tools.fetch_peer_models import SOURCES, is_fetched

    source = SOURCES[name]
    if not all(is_fetched(file, PEER_DIR) for file in (source.palm, source.landmarks)):
        pytest.skip(f"{name} peer models not fetched: run `python -m tools.fetch_peer_models` (make peer-models)")
    if source.palm.name.endswith(".tflite"):
        pytest.importorskip("ai_edge_litert", reason="LiteRT not installed (pip install 'fasthand[peer]')")
    return PEER_DIR


@pytest.fixture(scope="session")
def peer_dir() -> Path:
    """peer_models/ with the official MediaPipe model set (the default peer); skips without it."""
    return fetched_peer_dir("mediapipe")
