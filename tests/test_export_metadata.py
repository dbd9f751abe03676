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


def test_the_follow_confidence_is_written_only_when_calibrated_and_read_back():
    from runtime.model_info import parse_model_info

    calibrated = landmark_metadata(Path("lm.pt"), {"operating_point": {"tracking_confidence": 0.5,
                                                                       "follow_confidence": 0.03}})
    assert calibrated["follow_confidence"] == "0.03" and calibrated["tracking_confidence"] == "0.5"
    uncalibrated = landmark_metadata(Path("lm.pt"), {"operating_point": {"tracking_confidence": 0.5}})
    assert "follow_confidence" not in uncalibrated
    assert "follow_confidence" not in landmark_metadata(None, None)
    metadata = {**calibrated, "fasthand.kind": "landmarks", "fasthand.version": "1", "input_name": "image",
                "input_size": "[256, 256]", "layout": "NCHW", "color_order": "RGB",
                "normalization": json.dumps({"mean": [0, 0, 0], "std": [255, 255, 255]}),
                "output_layout": json.dumps({"heatmaps": "x"})}
    info = parse_model_info(metadata, "lm.onnx", "landmarks")
    assert info.follow_confidence == 0.03 and info.tracking_confidence == 0.5
