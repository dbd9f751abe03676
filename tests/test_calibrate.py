"""training/calibrate.py: threshold maths, negative boxes, the operating point's trip from the
weights' meta through the ONNX metadata into the runtime, --write-weights and CLI errors."""

import json
import shutil

import numpy as np
import onnx
import pytest
import torch

from export.exporter import ExportSettings, export_all
from runtime.model_info import FILE_NAMES
from models.checkpoint import load_weights, read_checkpoint, save_weights
from models.registry import build_model
from runtime.errors import ModelFileError
from runtime.model_info import parse_model_info
from runtime.model_info import DETECTION_THRESHOLD, TRACKING_CONFIDENCE
from runtime.pipeline import HandPipeline
from runtime.session import ModelSession
from tests.test_train_support import TINY_DETECTOR, TINY_LANDMARKS
from training import metrics
from training.calibrate import (NotCalibrated, ProbeHands, best_f1_threshold, detection_figures, inside_fraction, main,
                                negative_boxes, operating_points, write_operating_points, youden_threshold)


def box(x, y, side=10.0, score=None):
    b = [x, y, x + side, y + side]
    return b if score is None else [*b, score]


def test_f1_threshold_on_hand_made_detections():
    truths = [np.array([box(0, 0), box(50, 50)]), np.array([box(0, 0), box(30, 0)])]
    detections = [np.array([box(0, 0, score=0.9), box(50, 50, score=0.6), box(80, 80, score=0.3)]),
                  np.array([box(0, 0, score=0.8), box(100, 100, score=0.7), box(1, 1, score=0.2)])]
    scores, hits, total = metrics.match_detections(detections, truths, 0.5)
    # Ranked: 0.9 T, 0.8 T, 0.7 F, 0.6 T, 0.3 F, 0.2 F (0.2 overlaps a box already taken by 0.8).
    # F1 = 2 TP / (kept + 4): 0.4, 0.667, 0.571, 0.75, 0.667, 0.6 -> keep four, cut halfway to 0.3.
    chosen = best_f1_threshold(scores, hits, total)
    assert chosen["threshold"] == pytest.approx(0.45)
    assert (chosen["true_positives"], chosen["detections"]) == (3, 4)
    assert chosen["precision"] == pytest.approx(0.75) and chosen["recall"] == pytest.approx(0.75)
    assert chosen["f1"] == pytest.approx(0.75)
    at_half = detection_figures(scores, hits, total, 0.5)
    assert at_half["f1"] == pytest.approx(0.75) and at_half["detections"] == 4
    assert metrics.recall_at(detections, truths, chosen["threshold"]) == pytest.approx(chosen["recall"])


def test_f1_threshold_keeps_tied_scores_together_and_needs_a_true_positive():
    chosen = best_f1_threshold([0.5, 0.5, 0.4], [True, False, True], 2)
    assert chosen["threshold"] == pytest.approx(0.4) and chosen["f1"] == pytest.approx(0.8)
    with pytest.raises(NotCalibrated, match="no true positive"):
        best_f1_threshold([0.9, 0.2], [False, False], 3)


def test_f1_threshold_counts_the_probe_hands_of_the_frames_it_leaves_without_detection():
    scores, hits = [0.9, 0.6, 0.3], [True, True, False]
    # Four labelled hands; probe hands in a frame whose best detection scores 0.6 (no hit) and
    # in one without detection (a hit). Cut 0.75: 1 + 2 probes -> TP 2 of 3, F1 4 / 7; cut 0.45:
    # 2 + 1 probe -> TP 3 of 3, F1 6 / 7; cut 0.3: 3 + 1 -> TP 3 of 4, F1 6 / 8.
    probes = ProbeHands(np.array([0.6, -np.inf]), np.array([False, True]))
    chosen = best_f1_threshold(scores, hits, 4, probes)
    assert chosen["threshold"] == pytest.approx(0.45)
    assert (chosen["true_positives"], chosen["detections"], chosen["probe_hands"]) == (3, 3, 1)
    assert chosen["f1"] == pytest.approx(6 / 7)
    assert best_f1_threshold(scores, hits, 4)["f1"] == pytest.approx(4 / 6)
    assert detection_figures(scores, hits, 4, 0.75, probes)["f1"] == pytest.approx(4 / 7)


def test_youden_threshold_on_two_hand_made_distributions():
    positives = [0.6, 0.7, 0.8, 0.9]
    negatives = [0.1, 0.2, 0.3, 0.65]
    # J at each cut: 0.9 .25, 0.8 .5, 0.7 .75, 0.65 .5, 0.6 .75 (tie: the higher cut wins), then lower.
    chosen = youden_threshold(positives, negatives)
    assert chosen["threshold"] == pytest.approx(0.675)
    assert (chosen["tpr"], chosen["fpr"]) == (0.75, 0.0) and chosen["youden_j"] == 0.75
    separated = youden_threshold([0.5, 0.6], [0.1, 0.2])
    assert 0.2 < separated["threshold"] <= 0.5 and separated["youden_j"] == 1.0
    with pytest.raises(NotCalibrated, match="negative"):
        youden_threshold([0.5], [])


def test_negative_boxes_slide_off_the_hand_and_stay_in_the_image():
    hand = [100.0, 100.0, 140.0, 160.0]
    moved = negative_boxes(hand, (640, 480), np.array([hand]))
    assert [list(b) for b in moved] == [[60, 100, 100, 160], [140, 100, 180, 160], [100, 40, 140, 100],
                                        [100, 160, 140, 220]]
    near_edge = negative_boxes([10.0, 100.0, 50.0, 160.0], (640, 480), np.zeros((0, 4)))
    assert len(near_edge) == 3 and all(b[0] >= 10 for b in near_edge)
    other_hand = [140.0, 100.0, 180.0, 160.0]
    assert len(negative_boxes(hand, (640, 480), np.array([hand, other_hand]))) == 3
    assert inside_fraction([-40.5, 0, -0.5, 10], (100, 100)) == 0.0
    assert inside_fraction([-20.5, 0, 19.5, 10], (100, 100)) == pytest.approx(0.5)


def tiny_weights(folder, meta_extra=None):
    """A tiny detector and landmarks file; returns kind -> path."""
    torch.manual_seed(0)
    paths = {}
    for kind, arch in (("detector", TINY_DETECTOR), ("landmarks", TINY_LANDMARKS)):
        meta = {"data": ["synth-crops:4"], "steps": 2, **(meta_extra or {}).get(kind, {})}
        paths[kind] = save_weights(folder / f"{kind}-tiny.pt", build_model(kind, **arch), kind, meta)
    return paths


def test_operating_point_travels_from_weights_to_onnx_to_pipeline(tmp_path):
    paths = tiny_weights(tmp_path, {"detector": {"operating_point": {"score_threshold": 0.27}},
                                    "landmarks": {"operating_point": {"tracking_confidence": 0.31}}})
    out = tmp_path / "exports"
    export_all(ExportSettings(out=out, weights=paths, parity_count=1))
    det = ModelSession(out / FILE_NAMES["detector"]).info
    lm = ModelSession(out / FILE_NAMES["landmarks"]).info
    assert det.score_threshold == pytest.approx(0.27) and lm.tracking_confidence == pytest.approx(0.31)
    assert det.tracking_confidence is None and lm.score_threshold is None
    pipeline = HandPipeline(out)
    assert pipeline.detection_threshold == pytest.approx(0.27) and pipeline.detector.score_threshold == pytest.approx(0.27)
    assert pipeline.tracking_confidence == pytest.approx(0.31) and pipeline.tracker.confidence == pytest.approx(0.31)
    given = HandPipeline(out, detection_threshold=0.6, tracking_confidence=0.5)
    assert (given.detection_threshold, given.tracking_confidence) == (0.6, 0.5)


def test_exports_without_an_operating_point_carry_the_defaults(exported_metadata):
    assert float(exported_metadata["detector"]["score_threshold"]) == DETECTION_THRESHOLD
    assert float(exported_metadata["landmarks"]["tracking_confidence"]) == TRACKING_CONFIDENCE


def test_older_files_without_the_keys_load_and_the_pipeline_uses_the_defaults(exported_models, tmp_path):
    for name, key in ((FILE_NAMES["detector"], "score_threshold"), (FILE_NAMES["landmarks"], "tracking_confidence")):
        proto = onnx.load(str(exported_models / name))
        kept = [p for p in proto.metadata_props if p.key != key]
        del proto.metadata_props[:]
        proto.metadata_props.extend(kept)
        onnx.save(proto, str(tmp_path / name))
    assert ModelSession(tmp_path / FILE_NAMES["detector"]).info.score_threshold is None
    assert ModelSession(tmp_path / FILE_NAMES["landmarks"]).info.tracking_confidence is None
    pipeline = HandPipeline(tmp_path)
    assert (pipeline.detection_threshold, pipeline.tracking_confidence) == (DETECTION_THRESHOLD, TRACKING_CONFIDENCE)


@pytest.mark.parametrize("value", ["high", "1.5", "-0.1"])
def test_a_malformed_threshold_is_a_model_file_error(exported_metadata, value):
    metadata = dict(exported_metadata["detector"], score_threshold=value)
    with pytest.raises(ModelFileError, match="score_threshold"):
        parse_model_info(metadata, "x.onnx")
    metadata = dict(exported_metadata["landmarks"], tracking_confidence=value)
    with pytest.raises(ModelFileError, match="tracking_confidence"):
        parse_model_info(metadata, "y.onnx")


def fake_report():
    """A report as calibrate() makes it, with the fields operating_points reads."""
    return {"data": [{"spec": "labels:somewhere", "samples": 3, "dataset_size": 3}],
            "score_threshold": {"frames": 3, "gt_boxes": 4, "detections": 9,
                                "chosen": {"threshold": 0.3, "precision": 0.5, "recall": 0.75, "f1": 0.6}},
            "tracking_confidence": {"positives": {"count": 4}, "negatives": {"count": 12},
                                    "chosen": {"threshold": 0.42, "tpr": 0.9, "fpr": 0.1}}}


def test_write_weights_round_trip_keeps_weights_and_meta(tmp_path):
    paths = tiny_weights(tmp_path)
    before = {kind: read_checkpoint(path) for kind, path in paths.items()}
    points = operating_points(fake_report())
    written = write_operating_points(paths, points)
    assert sorted(written) == sorted(paths.values())
    for kind, path in paths.items():
        after = read_checkpoint(path)
        assert after["arch"] == before[kind]["arch"] and after["kind"] == kind
        assert after["state_dict"].keys() == before[kind]["state_dict"].keys()
        for name, tensor in before[kind]["state_dict"].items():
            assert torch.equal(after["state_dict"][name], tensor)
        meta = after["meta"]
        assert meta["data"] == ["synth-crops:4"] and meta["steps"] == 2
        assert meta["operating_point"]["calibrated_on"]["data"] == ["labels:somewhere"]
    _, det_meta = load_weights(paths["detector"], expected_kind="detector")
    _, lm_meta = load_weights(paths["landmarks"], expected_kind="landmarks")
    assert det_meta["operating_point"]["score_threshold"] == 0.3
    assert det_meta["operating_point"]["calibrated_on"]["gt_boxes"] == 4
    assert lm_meta["operating_point"]["tracking_confidence"] == 0.42
    assert lm_meta["operating_point"]["calibrated_on"]["negatives"] == 12


def test_a_failed_calibration_writes_nothing():
    report = fake_report()
    report["score_threshold"] = {**report["score_threshold"], "error": "no true positive"}
    del report["score_threshold"]["chosen"]
    with pytest.raises(NotCalibrated, match="no true positive"):
        operating_points(report)


def run_cli(capsys, *args):
    code = main([str(a) for a in args])
    return code, capsys.readouterr().err


def test_cli_refuses_two_files_of_one_kind(tmp_path, exported_models, capsys):
    paths = tiny_weights(tmp_path)
    other = shutil.copy(paths["detector"], tmp_path / "detector-copy.pt")
    code, err = run_cli(capsys, "--exports", exported_models, "--data", "synth-frames:1:1",
                        "--write-weights", paths["detector"], other)
    assert code == 2 and "both hold detector weights" in err


def test_cli_refuses_a_model_file_of_the_wrong_kind(tmp_path, exported_models, capsys):
    shutil.copy(exported_models / FILE_NAMES["landmarks"], tmp_path / FILE_NAMES["detector"])
    shutil.copy(exported_models / FILE_NAMES["landmarks"], tmp_path / FILE_NAMES["landmarks"])
    code, err = run_cli(capsys, "--exports", tmp_path, "--data", "synth-frames:1:1")
    assert code == 2 and "a detector model is needed" in err


def test_cli_refuses_missing_models_and_bad_weights_files(tmp_path, capsys):
    code, err = run_cli(capsys, "--exports", tmp_path / "absent", "--data", "synth-frames:1:1")
    assert code == 2 and "is not a folder" in err
    code, err = run_cli(capsys, "--exports", tmp_path, "--data", "synth-frames:1:1")
    assert code == 2 and "does not exist" in err
    code, err = run_cli(capsys, "--exports", tmp_path, "--data", "synth-frames:1:1",
                        "--write-weights", tmp_path / "none.pt")
    assert code == 2 and "none.pt" in err


def test_cli_with_a_detector_that_finds_no_hand_reports_and_writes_nothing(tmp_path, exported_models, capsys):
    paths = tiny_weights(tmp_path)
    before = {kind: path.read_bytes() for kind, path in paths.items()}
    out = tmp_path / "calibration.json"
    code, err = run_cli(capsys, "--exports", exported_models, "--data", "synth-frames:2:7", "--json", out,
                        "--write-weights", paths["detector"], paths["landmarks"])
    assert code == 1 and "no true positive" in err and "no weights file was written" in err
    assert all(path.read_bytes() == before[kind] for kind, path in paths.items())
    report = json.loads(out.read_text())
    det, lm = report["score_threshold"], report["tracking_confidence"]
    assert report["samples"] == 2 and det["gt_boxes"] >= 2 and "chosen" not in det
    assert det["at_default"]["threshold"] == 0.5 and det["at_default"]["true_positives"] == 0
    assert lm["positives"]["count"] >= 2 and lm["negatives"]["count"] >= 1
    assert lm["positives"]["p5"] <= lm["positives"]["p50"] <= lm["positives"]["p95"]
    assert 0.0 <= lm["chosen"]["threshold"] <= 1.0


def test_pipeline_choice_drops_low_presence_detections_and_writes_both_thresholds():
    from training.calibrate import Gathered, operating_points, pipeline_section
    from training.evaluation.detections import DetectionRecords

    hand = np.array([10, 10, 50, 50], np.float64)
    frames = DetectionRecords()
    # frame 1: the hand (score 0.9, presence 0.8) and a false box scoring high with low presence
    frames.detections.append(np.array([[*hand, 0.9], [60, 60, 90, 90, 0.95]]))
    frames.truths.append(hand[None])
    # frame 2: a hand-free photo with one false box (presence 0.3)
    frames.detections.append(np.array([[5, 5, 30, 30, 0.92]]))
    frames.truths.append(np.zeros((0, 4)))
    # the pipeline reports the hand in a box of its own (its second pass), IoU 0.39 with the label
    reported = [np.array([[20, 20, 60, 60, 0.9], [60, 60, 90, 90, 0.95]]), frames.detections[1]]
    gathered = Gathered(frames=frames, presence=[np.array([0.8, 0.1]), np.array([0.3])], reported=reported)
    section = pipeline_section(gathered, youden=0.62)
    chosen = section["chosen"]
    assert chosen["f1"] == pytest.approx(1.0) and 0.3 < chosen["tracking_confidence"] <= 0.8
    assert chosen["tracking_confidence"] == pytest.approx(0.35)  # the lowest presence threshold of F1 1
    assert chosen["score_threshold"] <= 0.9
    assert any(t["tracking_confidence"] == pytest.approx(0.62) for t in section["tried"])
    assert all(t["tracking_confidence"] <= 0.8 for t in section["tried"])  # above 0.8 no hand is left
    report = {"data": [{"spec": "labels:x"}], "pipeline": section,
              "score_threshold": {"frames": 2, "gt_boxes": 1, "detections": 3, "chosen": {}},
              "tracking_confidence": {"chosen": {"threshold": 0.97}}}
    points = operating_points(report)
    assert points["landmarks"]["tracking_confidence"] == chosen["tracking_confidence"]
    assert points["detector"]["score_threshold"] == chosen["score_threshold"]
    assert points["landmarks"]["calibrated_on"]["youden_threshold"] == 0.97
    assert pipeline_section(Gathered(frames=frames), youden=0.5) == {}
