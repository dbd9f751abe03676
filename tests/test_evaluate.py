"""``python -m training.evaluate`` end to end on a tiny labelled dataset with the exported
(random-weight) models: flags, report.json keys, exit codes."""

import json

import cv2
import numpy as np
import pytest

from benchmarks import accuracy
from training.evaluate import main
from training.labels_json import write_labels
from training.sample import HandAnnotation, Sample


@pytest.fixture
def tiny_labels(tmp_path):
    """Three 320x240 images, one labelled hand each, written as a labels.json dataset folder."""
    rng = np.random.default_rng(0)
    folder = tmp_path / "data"
    (folder / "images").mkdir(parents=True)
    samples = []
    for i in range(3):
        image = rng.integers(0, 255, (240, 320, 3), dtype=np.uint8)
        cv2.imwrite(str(folder / "images" / f"{i}.png"), image)
        hand = HandAnnotation(rng.uniform(100, 200, (21, 2)), np.ones(21, bool), [95.0, 95.0, 205.0, 205.0], "right")
        samples.append((Sample(image, [hand], "test"), f"images/{i}.png"))
    write_labels(folder, samples, {"generator": "test fixture"})
    return f"labels:{folder}"


def test_evaluate_landmarks_and_detector_end_to_end(exported_models, tiny_labels, tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["--exports", str(exported_models), "--data", tiny_labels, "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["samples"] == 3
    lm = report["landmarks"]
    assert lm["hands"] == 3 and lm["visible_keypoints"] == 63
    for value in (lm["paper"]["pck@0.2"], lm["pck@0.2_box"], lm["auc_pck_0_30px"]):
        assert 0.0 <= value <= 1.0
    assert lm["epe_px"] > 0 and lm["paper"]["sse"] > 0 and lm["paper"]["epe_root_relative"] > 0
    assert set(lm["per_keypoint_pck@0.2_box"]) >= {"wrist", "index_tip"}
    assert len(lm["pck_curve_px"]["pck"]) == 20
    det = report["detector"]
    assert det["frames"] == 3 and det["gt_boxes"] == 3
    assert det["ap@0.5"] is None or 0.0 <= det["ap@0.5"] <= 1.0
    pipeline = report["pipeline"]
    assert pipeline["hands"] == 3 and 0 <= pipeline["hands_found"] <= 3 and pipeline["match_iou"] == 0.3
    assert pipeline["detection_threshold"] == 0.5  # the value the exported detector file carries
    assert {m["kind"] for m in report["models"]} == {"landmarks", "detector"}
    assert all(m["weights_warning"] for m in report["models"])  # the fixture's weights are random
    png = cv2.imread(str(out / "pck_curve.png"))
    assert png is not None and png.shape[0] > 100


def test_evaluate_single_landmark_file(exported_models, tiny_labels, tmp_path):
    out = tmp_path / "lm"
    assert main(["--model-file", str(exported_models / "fasthand_landmarks.onnx"), "--data", tiny_labels,
                 "--out", str(out), "--limit", "2"]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["samples"] == 2 and report["landmarks"]["hands"] == 2 and "detector" not in report


def test_evaluate_bad_inputs_exit_2(exported_models, tiny_labels, tmp_path, capsys):
    assert main(["--model-file", str(tmp_path / "missing.onnx"), "--data", tiny_labels, "--out", str(tmp_path)]) == 2
    assert "does not exist" in capsys.readouterr().err
    (tmp_path / "labels.json").write_text("[]")
    assert main(["--exports", str(exported_models), "--data", f"labels:{tmp_path}", "--out", str(tmp_path)]) == 2
    assert "holds no samples" in capsys.readouterr().err
    assert main(["--exports", str(exported_models), "--data", "nonsense", "--out", str(tmp_path)]) == 2
    assert "cannot parse dataset spec" in capsys.readouterr().err
    assert main(["--data", tiny_labels, "--out", str(tmp_path)]) == 2
    assert "no model given" in capsys.readouterr().err


def test_evaluate_checkpoint_is_exported_first(tiny_labels, tmp_path):
    import torch

    from models.checkpoint import save_weights
    from models.registry import build_model

    torch.manual_seed(0)
    checkpoint = save_weights(tmp_path / "lm.pt", build_model("landmarks").eval(), "landmarks", {"steps": 0})
    out = tmp_path / "ckpt"
    assert main(["--model-file", str(checkpoint), "--data", tiny_labels, "--out", str(out), "--limit", "1"]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["landmarks"]["hands"] == 1
    (model,) = report["models"]
    assert model["kind"] == "landmarks" and model["weights"] == "trained" and not model["weights_warning"]


def test_pipeline_figure_is_the_accuracy_benchmarks_fasthand_figure(exported_models, tiny_labels, tmp_path):
    out = tmp_path / "report"
    assert main(["--exports", str(exported_models), "--data", tiny_labels, "--out", str(out),
                 "--detection-threshold", "0.9"]) == 0
    pipeline = json.loads((out / "report.json").read_text())["pipeline"]
    assert accuracy.main(["--models", "fasthand", "--exports", str(exported_models), "--data", tiny_labels,
                          "--json", str(tmp_path / "accuracy.json")]) == 0
    benchmark = json.loads((tmp_path / "accuracy.json").read_text())["labelled"][tiny_labels]["fasthand"]["pipeline"]
    assert benchmark == {key: pipeline[key] for key in benchmark}


def test_detector_flag_takes_a_checkpoint_and_a_file_of_the_wrong_kind_is_refused(exported_models, tiny_labels,
                                                                                   tmp_path, capsys):
    from models.checkpoint import save_weights
    from models.registry import build_model
    from test_train_support import TINY_DETECTOR

    weights = save_weights(tmp_path / "det.pt", build_model("detector", **TINY_DETECTOR), "detector", {})
    out = tmp_path / "det"
    assert main(["--detector", str(weights), "--data", tiny_labels, "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["detector"]["frames"] == 3 and "landmarks" not in report
    assert main(["--landmarks", str(exported_models / "fasthand_detector.onnx"), "--data", tiny_labels,
                 "--out", str(out)]) == 2
    assert "detector model, but a landmarks model is needed here" in capsys.readouterr().err
    assert main(["--model-file", str(weights), "--detector", str(weights), "--data", tiny_labels, "--out", str(out)]) == 2
    assert "both name the detector model" in capsys.readouterr().err
