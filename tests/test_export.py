"""The exported ONNX files: checker, opset, single file, names, shapes, metadata, parity."""

import json

import numpy as np
import onnx
import pytest
import torch

from export.exporter import ExportSettings, random_model
from export.parity import PARITY_TOLERANCE, cpu_session
from export.sample_images import parity_inputs
from models.detector import decode_boxes
from models.registry import build_model

FILES = {"detector": "fasthand_detector.onnx", "landmarks": "fasthand_landmarks.onnx"}
COMMON_KEYS = {"fasthand.kind", "fasthand.version", "input_name", "input_size", "layout",
               "color_order", "normalization", "output_layout", "training", "weights_warning"}
EXPECTED_KEYS = {
    "landmarks": COMMON_KEYS | {"keypoint_names", "heatmap_size", "crop_scale", "heatmap_sigma", "tracking_confidence",
                                "box_margin"},
    "detector": COMMON_KEYS | {"letterbox", "score_threshold"},
}


@pytest.mark.parametrize("kind", FILES)
def test_checker_opset_and_single_file(exported_models, kind):
    path = exported_models / FILES[kind]
    onnx.checker.check_model(str(path), full_check=True)
    proto = onnx.load(str(path), load_external_data=False)
    assert max(o.version for o in proto.opset_import if o.domain in ("", "ai.onnx")) >= 17
    assert all(t.data_location != onnx.TensorProto.EXTERNAL for t in proto.graph.initializer)
    assert sorted(p.name for p in exported_models.iterdir() if p.name.startswith(FILES[kind])) == [FILES[kind]]


def test_landmark_io(exported_models):
    session = cpu_session(exported_models / FILES["landmarks"])
    (inp,) = session.get_inputs()
    assert (inp.name, inp.shape, inp.type) == ("image", [1, 3, 256, 256], "tensor(float)")
    assert [(o.name, o.shape) for o in session.get_outputs()] == [("heatmaps", [1, 21, 64, 64])]


def test_detector_io(exported_models):
    session = cpu_session(exported_models / FILES["detector"])
    (inp,) = session.get_inputs()
    assert (inp.name, inp.shape) == ("image", [1, 3, 256, 256])
    (boxes, scores) = session.get_outputs()
    assert boxes.name == "boxes" and scores.name == "scores"
    n = boxes.shape[1]
    assert boxes.shape == [1, n, 4] and scores.shape == [1, n] and n > 1000


@pytest.mark.parametrize("kind", FILES)
def test_metadata_keys_and_values(exported_metadata, kind):
    meta = exported_metadata[kind]
    assert set(meta) == EXPECTED_KEYS[kind]
    assert meta["fasthand.kind"] == kind
    assert meta["input_name"] == "image" and meta["layout"] == "NCHW" and meta["color_order"] == "RGB"
    assert json.loads(meta["input_size"]) == [256, 256]
    assert json.loads(meta["normalization"]) == {"mean": [0, 0, 0], "std": [255, 255, 255]}
    assert json.loads(meta["training"])["weights"] == "random"
    assert "random" in meta["weights_warning"]
    outputs = json.loads(meta["output_layout"])
    assert set(outputs) == ({"heatmaps"} if kind == "landmarks" else {"boxes", "scores"})


def test_landmark_metadata_values(exported_metadata):
    meta = exported_metadata["landmarks"]
    names = json.loads(meta["keypoint_names"])
    assert len(names) == 21 and names[0] == "wrist" and names[20] == "pinky_tip"
    assert json.loads(meta["heatmap_size"]) == [64, 64]
    assert float(meta["crop_scale"]) == 1.5 and float(meta["heatmap_sigma"]) > 0
    assert float(meta["box_margin"]) == 0.1


def test_detector_metadata_values(exported_metadata):
    assert json.loads(exported_metadata["detector"]["letterbox"]) == {"align": "centre", "pad_value": 0}


def test_parity_inputs_are_real_photos_or_natural_images(tmp_path):
    inputs, source = parity_inputs("landmarks", 2, tmp_path / "absent")
    assert "procedural" in source and len(inputs) == 2
    for x in inputs:
        assert x.shape == (1, 3, 256, 256) and x.dtype == np.float32
        assert 0 <= x.min() and x.max() <= 1
        # Natural images are smooth: neighbouring pixels differ far less than the image varies.
        assert np.abs(np.diff(x, axis=3)).mean() < 0.25 * x.std()


@pytest.mark.parametrize("kind", FILES)
def test_parity_with_pytorch_on_real_inputs(exported_models, kind):
    model = random_model(kind, ExportSettings().random_seed)
    session = cpu_session(exported_models / FILES[kind])
    inputs, _ = parity_inputs(kind, 2)
    for x in inputs:
        got = session.run(None, {"image": x})
        with torch.no_grad():
            expected = model(torch.from_numpy(x))
        expected = expected if isinstance(expected, tuple) else (expected,)
        assert len(got) == len(expected)
        for e, g in zip(expected, got):
            assert np.abs(e.numpy() - g).max() <= PARITY_TOLERANCE


def test_in_graph_decoding_equals_decode_boxes_of_forward_raw(exported_models):
    model = random_model("detector", ExportSettings().random_seed)
    (x,), _ = parity_inputs("detector", 1)
    boxes, scores = cpu_session(exported_models / FILES["detector"]).run(None, {"image": x})
    with torch.no_grad():
        deltas, logits = model.forward_raw(torch.from_numpy(x))
    assert np.abs(decode_boxes(deltas, model.anchors).numpy() - boxes).max() <= PARITY_TOLERANCE
    assert np.abs(torch.sigmoid(logits).numpy() - scores).max() <= PARITY_TOLERANCE


def test_export_from_a_checkpoint_names_it_and_matches_it(tmp_path):
    from export.__main__ import main
    from models.checkpoint import load_weights, save_weights

    torch.manual_seed(3)
    path = save_weights(tmp_path / "landmarks.pt", build_model("landmarks"), "landmarks",
                        {"data": "unit-test", "steps": 1})
    out = tmp_path / "out"
    assert main(["--out", str(out), "--only", "landmarks", "--landmarks-weights", str(path),
                 "--parity-count", "1"]) == 0
    proto = onnx.load(str(out / FILES["landmarks"]))
    meta = {p.key: p.value for p in proto.metadata_props}
    assert "weights_warning" not in meta
    training = json.loads(meta["training"])
    assert training == {"weights": "trained", "checkpoint": "landmarks.pt", "data": "unit-test", "steps": 1}
    model, _ = load_weights(path, expected_kind="landmarks")
    (x,), _ = parity_inputs("landmarks", 1, seed=5)
    (got,) = cpu_session(out / FILES["landmarks"]).run(None, {"image": x})
    with torch.no_grad():
        assert np.abs(model(torch.from_numpy(x)).numpy() - got).max() <= PARITY_TOLERANCE


def test_parity_check_catches_a_different_network(exported_models):
    from export.parity import ParityError, check_parity

    other = random_model("landmarks", seed=ExportSettings().random_seed + 1)
    inputs, _ = parity_inputs("landmarks", 1)
    with pytest.raises(ParityError, match="differs from PyTorch"):
        check_parity(other, exported_models / FILES["landmarks"], inputs)
