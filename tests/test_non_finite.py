"""Issue 14 case 5: a NaN anywhere is caught where it enters, never written on."""

import json
import math

import numpy as np
import pytest

from runtime.results import FrameResult, Hand, json_number
from training.evaluation.landmarks import KeypointRecords, landmark_report
from training.labels_json import iter_records
from training.sample import HandAnnotation


def test_json_lines_write_null_for_non_finite_numbers():
    landmarks = np.ones((21, 3), np.float32)
    landmarks[3, 0] = np.nan
    hand = Hand(np.array([0, 0, np.inf, 5], np.float32), float("nan"), 1, landmarks)
    text = json.dumps(FrameResult(0, [hand], {"total": float("nan")}).to_json(), allow_nan=False)
    record = json.loads(text)["hands"][0]
    assert record["box"][2] is None and record["score"] is None and record["landmarks"][3][0] is None
    assert json_number(1.23456, 2) == 1.23 and json_number(-math.inf, 2) is None


def test_a_nan_keypoint_in_a_labels_file_names_file_record_and_hand(tmp_path):
    keypoints = [[10.0 + k, 20.0, 1] for k in range(21)]
    keypoints[4][1] = float("nan")
    (tmp_path / "labels.json").write_text(json.dumps([{"image": "a.jpg", "hands": [{"keypoints": keypoints}]}]))
    with pytest.raises(ValueError, match=r"record 0 hand 0: 'keypoints' rows \[4\] hold NaN"):
        list(iter_records(tmp_path))


def test_evaluation_counts_non_finite_predictions_as_wrong():
    records = KeypointRecords()
    truth = np.stack([np.arange(21.0), np.arange(21.0)], axis=1) * 3 + 50
    hand = HandAnnotation(truth, np.ones(21, bool), np.array([40, 40, 130, 130], np.float64))
    records.add(truth.copy(), hand, (200, 200))
    broken = truth.copy()
    broken[0, 0] = np.nan
    records.add(broken, hand, (200, 200))
    report = landmark_report(records, 0.2)
    assert report["non_finite_predictions"] == 1 and report["pck@0.2_box"] == pytest.approx(0.5)


def test_training_skips_non_finite_steps_and_stops_after_the_patience(monkeypatch):
    torch = pytest.importorskip("torch")
    from training import train

    class Stub:
        nonfinite_steps = 0
        step = 7
        config = type("Config", (), {"grad_clip": 0.0})()

    model = torch.nn.Linear(2, 1)
    before = [p.detach().clone() for p in model.parameters()]
    stub = Stub()
    stub.model = model
    stub.optimizer = torch.optim.SGD(model.parameters(), lr=0.1)
    stub.scheduler = torch.optim.lr_scheduler.LambdaLR(stub.optimizer, lambda _: 1.0)
    stub.task = type("Task", (), {"loss": lambda self, batch: model(batch).sum() * float("nan")})()
    stub.batch_in_epoch = 0
    monkeypatch.setattr(train, "NONFINITE_PATIENCE", 3)
    for _ in range(2):
        train.Trainer.train_step(stub, torch.ones(1, 2))
    assert all(torch.equal(a, b) for a, b in zip(before, model.parameters()))
    with pytest.raises(train.TrainingDiverged, match="3 steps in a row"):
        train.Trainer.train_step(stub, torch.ones(1, 2))


def test_export_refuses_weights_holding_nan(tmp_path):
    torch = pytest.importorskip("torch")
    from models.checkpoint import CheckpointError, load_weights, save_weights
    from models.registry import build_model

    model = build_model("detector")
    with torch.no_grad():
        next(model.parameters()).fill_(float("nan"))
    path = save_weights(tmp_path / "detector-nan.pt", model, "detector", {})
    with pytest.raises(CheckpointError, match="NaN"):
        load_weights(path, expected_kind="detector")
