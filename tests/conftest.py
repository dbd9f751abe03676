"""Shared pytest fixtures.

``exported_models``: both FastHand networks exported once per test session (random
weights, parity-checked on one input each) into a temporary folder; returns that
folder (pathlib.Path) holding fasthand_detector.onnx and fasthand_landmarks.onnx.
``exported_metadata``: their metadata_props as kind -> {key: value}.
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
