"""The whole pipeline on exported (random-weight) models: shapes, sizes, channels, JSON, several hands."""

import json
import logging

import numpy as np
import pytest

from runtime.detector import Detection, HandDetector
from runtime.errors import FrameFormatError, ModelFileError
from runtime.landmarks import LandmarkEstimator
from runtime.pipeline import HandPipeline
from runtime.results import STAGES


@pytest.fixture(scope="module")
def pipeline(exported_models):
    return HandPipeline(exported_models)


@pytest.fixture(scope="module")
def eager(exported_models):
    """Threshold 0 so the random detector reports hands: exercises the multi-hand path."""
    return HandPipeline(exported_models, detection_threshold=0.0, max_hands=3)


def _check_result(result, frame_shape):
    assert set(result.time_ms) == set(STAGES)
    assert all(v >= 0 for v in result.time_ms.values())
    for hand in result.hands:
        assert hand.box.shape == (4,) and hand.box.dtype == np.float32
        assert hand.landmarks.shape == (21, 3) and hand.landmarks.dtype == np.float32
        assert np.isfinite(hand.landmarks).all()
        assert isinstance(hand.track_id, int) and 0.0 <= hand.score <= 1.0
        h, w = frame_shape[:2]
        assert -0.5 <= hand.box[0] <= hand.box[2] <= w - 0.5 and -0.5 <= hand.box[1] <= hand.box[3] <= h - 0.5


@pytest.mark.parametrize("shape", [(480, 640, 3), (1, 1, 3), (7, 1000, 3), (1000, 7, 3), (3000, 4000, 3)])
def test_odd_frame_sizes(eager, shape):
    frame = np.random.default_rng(0).integers(0, 255, shape, dtype=np.uint8)
    result = eager.process(frame)
    _check_result(result, shape)
    assert 1 <= len(result.hands) <= 3


@pytest.mark.parametrize("shape", [(120, 160), (120, 160, 1), (120, 160, 4)])
def test_grayscale_and_bgra_are_converted_with_a_note(pipeline, shape, caplog):
    frame = np.full(shape, 90, np.uint8)
    with caplog.at_level(logging.WARNING, logger="fasthand"):
        result = pipeline.process(frame)
    assert result.notes and "converted" in result.notes[0]
    _check_result(result, shape)


@pytest.mark.parametrize("frame", [np.zeros((0, 0, 3), np.uint8), np.zeros((8, 8, 3), np.float64),
                                   np.zeros((8, 8, 2), np.uint8), np.zeros((8, 8, 5), np.uint8), None])
def test_bad_frames_raise(pipeline, frame):
    with pytest.raises(FrameFormatError):
        pipeline.process(frame)


def test_frame_index_and_json_format(exported_models):
    pipeline = HandPipeline(exported_models, detection_threshold=0.0, max_hands=2)
    frame = np.random.default_rng(1).integers(0, 255, (240, 320, 3), dtype=np.uint8)
    results = [pipeline.process(frame) for _ in range(3)]
    assert [r.frame_index for r in results] == [0, 1, 2]
    record = json.loads(json.dumps(results[-1].to_json()))
    assert set(record) == {"frame", "time_ms", "hands"} and record["frame"] == 2
    assert record["hands"], "threshold 0 must report hands"
    hand = record["hands"][0]
    assert set(hand) == {"box", "score", "track_id", "landmarks"}
    assert len(hand["box"]) == 4 and len(hand["landmarks"]) == 21 and all(len(p) == 3 for p in hand["landmarks"])
    ids = [h.track_id for h in results[-1].hands]
    assert len(set(ids)) == len(ids)


def test_given_boxes_give_several_hands_with_stable_ids(pipeline):
    frame = np.random.default_rng(2).integers(0, 255, (480, 640, 3), dtype=np.uint8)
    boxes = np.array([[50, 60, 150, 200], [400, 100, 520, 260]], np.float32)
    first = pipeline.process_with_boxes(frame, boxes)
    second = pipeline.process_with_boxes(frame, boxes + 3)
    assert len(first.hands) == 2
    assert [h.track_id for h in first.hands] == [h.track_id for h in second.hands]
    assert second.time_ms["detector_model"] == 0.0 and second.time_ms["landmark_model"] > 0
    region_centres = (boxes[:, :2] + boxes[:, 2:]) / 2
    for hand, centre, box in zip(second.hands, region_centres, boxes):
        side = 1.5 * max(box[2] - box[0], box[3] - box[1])
        assert (np.abs(hand.landmarks[:, :2] - (centre + 3)) <= side / 2 + 1).all()


def test_reset_forgets_tracks(pipeline):
    frame = np.zeros((240, 320, 3), np.uint8)
    first = pipeline.process_with_boxes(frame, [[10, 10, 60, 60]]).hands[0].track_id
    assert pipeline.process_with_boxes(frame, [[10, 10, 60, 60]]).hands[0].track_id == first
    pipeline.reset()
    assert pipeline.process_with_boxes(frame, [[10, 10, 60, 60]]).hands[0].track_id != first


def test_stabilize_false_keeps_raw_boxes(exported_models):
    pipeline = HandPipeline(exported_models, stabilize=False)
    frame = np.zeros((240, 320, 3), np.uint8)
    pipeline.process_with_boxes(frame, [[10, 10, 60, 60]])
    result = pipeline.process_with_boxes(frame, [[14, 10, 64, 60]])
    assert np.allclose(result.hands[0].box, [14, 10, 64, 60])


def test_public_stage_classes(pipeline):
    frame = np.random.default_rng(3).integers(0, 255, (480, 640, 3), dtype=np.uint8)
    detector = HandDetector(pipeline.detector_session, score_threshold=0.0, max_detections=4)
    found = detector.detect(frame)
    assert 1 <= len(found) <= 4 and all(isinstance(d, Detection) for d in found)
    assert [d.score for d in found] == sorted((d.score for d in found), reverse=True)
    points = LandmarkEstimator(pipeline.landmark_session).estimate(frame, (200, 150, 330, 300))
    assert points.shape == (21, 3) and points.dtype == np.float32
    assert ((points[:, 2] >= 0) & (points[:, 2] <= 1)).all()
    with pytest.raises(ValueError, match="not a detector"):
        HandDetector(pipeline.landmark_session)


def test_weights_warning_is_exposed_and_logged(exported_models, caplog):
    with caplog.at_level(logging.WARNING, logger="fasthand"):
        pipeline = HandPipeline(exported_models)
    if pipeline.detector_session.info.weights_are_random:
        assert pipeline.weights_warnings and "random" in caplog.text.lower()


def test_missing_models_say_make_export(tmp_path, exported_models):
    with pytest.raises(ModelFileError, match="make export"):
        HandPipeline(tmp_path)
    with pytest.raises(ModelFileError, match="landmarks model is needed"):
        HandPipeline(exported_models, landmarks_path=exported_models / "fasthand_detector.onnx")
