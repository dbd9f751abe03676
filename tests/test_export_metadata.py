"""export.metadata: the landmark file records the heatmap sigma its weights were trained with."""

import json
from pathlib import Path

from export.metadata import landmark_metadata
from models.conventions import HEATMAP_SIGMA


def test_heatmap_sigma_comes_from_the_checkpoint_training_config():
    meta = {"data": ["synth-crops:8"], "steps": 3, "config": {"heatmap_sigma": 3.0}}
    props = landmark_metadata(Path("runs/x/landmarks.pt"), meta)
    assert float(props["heatmap_sigma"]) == 3.0
    assert json.loads(props["training"])["config"]["heatmap_sigma"] == 3.0


def test_heatmap_sigma_defaults_without_a_training_config():
    assert float(landmark_metadata(None, None)["heatmap_sigma"]) == HEATMAP_SIGMA
    old_meta = {"data": ["synth-crops:8"], "steps": 3}
    assert float(landmark_metadata(Path("old.pt"), old_meta)["heatmap_sigma"]) == HEATMAP_SIGMA
