"""The evaluation library (training/evaluation/): matching and scoring a pipeline's hands,
model resolution, data opening, and evaluate() called with an EvalConfig."""

import json

import cv2
import numpy as np
import pytest

from runtime.model_info import DETECTOR_FILE, LANDMARKS_FILE
from runtime.results import FrameResult, Hand
from training.evaluation.data import open_data, read_samples
from runtime.errors import InputError
from training.evaluation.full_pipeline import MISSED, found_score, record_found, record_process, record_still
from training.evaluation.landmarks import KeypointRecords, pck_by_group, scored_hands
from training.evaluation.model_files import ModelFiles, ModelNames, resolve_models
from training.evaluation.run import EvalConfig, evaluate
from training.sample import HandAnnotation, Sample


def labelled_hand(offset: float = 0.0) -> HandAnnotation:
    rng = np.random.default_rng(3)
    keypoints = rng.uniform(40, 100, (21, 2)) + offset
    return HandAnnotation(keypoints, np.ones(21, bool), [*keypoints.min(0) - 5, *keypoints.max(0) + 5])


def found_hand(keypoints: np.ndarray, box) -> Hand:
    landmarks = np.column_stack([keypoints, np.ones(21)]).astype(np.float32)
    return Hand(np.asarray(box, np.float32), 0.9, 1, landmarks)


def test_perfect_predictions_score_one():
    hands = [labelled_hand(), labelled_hand(200.0)]
    records = KeypointRecords()
    record_found(records, hands, [found_hand(h.keypoints, h.box) for h in reversed(hands)], (400, 400), 0.3)
    report = found_score(records)
    assert report["hands"] == report["hands_found"] == 2 and report["recall"] == 1.0
    assert report["pck@0.2_box"] == report["paper_pck@0.2"] == report["auc_pck_0_30px"] == 1.0
    assert report["epe_px_found_hands"] == 0.0


def test_nothing_found_scores_zero_and_far_boxes_do_not_match():
    hands = [labelled_hand(), labelled_hand(200.0)]
    records = KeypointRecords()
    record_found(records, hands[:1], [], (400, 400), 0.3)
    far = hands[0].box + 150.0  # right keypoints, but a box that does not overlap the labelled one
    record_found(records, hands[1:], [found_hand(hands[1].keypoints, far)], (400, 400), 0.3)
    assert np.all(np.asarray(records.pred) == MISSED)
    report = found_score(records)
    assert report["hands"] == 2 and report["hands_found"] == 0 and report["recall"] == 0.0
    assert report["pck@0.2_box"] == report["paper_pck@0.2"] == report["auc_pck_0_30px"] == 0.0
    assert report["epe_px_found_hands"] is None
    assert found_score(KeypointRecords())["recall"] is None
    assert report["frames"] == 2 and report["frames_with_false_hand"] == 0.5 and report["false_hands_per_frame"] == 0.5


def test_pck_is_also_given_per_view_of_the_hand():
    """A right palm found exactly, the back of a left hand missed, a hand without handedness found."""
    palm, back, unknown = labelled_hand(), labelled_hand(200.0), labelled_hand(100.0)
    palm.keypoints[[0, 5, 17]] = (100, 200), (130, 120), (70, 125)  # index MCP right of the pinky's
    back.keypoints[[0, 5, 17]] = (300, 400), (330, 320), (270, 325)
    palm.handedness, back.handedness = "right", "left"
    records = KeypointRecords()
    record_found(records, [palm, back, unknown], [found_hand(h.keypoints, h.box) for h in (palm, unknown)],
                 (400, 400), 0.3)
    assert found_score(records)["by_view"] == {"palm": {"hands": 1, "pck@0.2_box": 1.0},
                                               "back": {"hands": 1, "pck@0.2_box": 0.0},
                                               "unknown": {"hands": 1, "pck@0.2_box": 1.0}}


def test_pck_is_also_given_per_direction_the_hand_points():
    """An upright hand found exactly, a hand pointing down missed."""
    up, down = labelled_hand(), labelled_hand(200.0)
    up.keypoints[[0, 9]] = (100, 200), (100, 120)
    down.keypoints[[0, 9]] = (300, 220), (305, 300)
    records = KeypointRecords()
    record_found(records, [up, down], [found_hand(up.keypoints, up.box)], (400, 400), 0.3)
    assert records.directions == ["up", "down"]
    assert found_score(records)["by_direction"] == {"up": {"hands": 1, "pck@0.2_box": 1.0},
                                                    "down": {"hands": 1, "pck@0.2_box": 0.0}}
    assert pck_by_group(records, records.directions, ("sideways",), 0.2) == {}


def test_hands_found_on_hand_free_frames_are_false_hands():
    records = KeypointRecords()
    stray = labelled_hand()
    record_found(records, [], [found_hand(stray.keypoints, stray.box)], (400, 400), 0.3)
    record_found(records, [], [], (400, 400), 0.3)
    report = found_score(records)
    assert report["hands"] == 0 and report["recall"] is None
    assert report["frames"] == 2 and report["frames_with_false_hand"] == 0.5
    assert found_score(KeypointRecords())["frames_with_false_hand"] is None


class ScriptedPipeline:
    """A pipeline that finds the given hands on each process() call and counts its resets."""

    def __init__(self, *calls: list[Hand]) -> None:
        self.calls = list(calls)
        self.resets = 0

    def reset(self, frame_rate=None) -> None:
        self.resets += 1

    def process(self, frame) -> FrameResult:
        return FrameResult(0, self.calls.pop(0))


def test_a_still_resets_the_pipeline_and_a_second_call_keeps_its_state():
    hand = labelled_hand()
    image = np.zeros((300, 400, 3), np.uint8)
    pipeline = ScriptedPipeline([], [found_hand(hand.keypoints, hand.box)])
    first, second = KeypointRecords(), KeypointRecords()
    record_still(pipeline, image, [hand], first, 0.3)
    record_process(pipeline, image, [hand], second, 0.3)
    assert pipeline.resets == 1 and not pipeline.calls
    assert found_score(first)["hands_found"] == 0 and found_score(second)["hands_found"] == 1
    assert second.sizes == [(400, 300)]


def test_only_hands_with_a_visible_keypoint_are_scored():
    hidden = HandAnnotation(np.zeros((21, 2)), np.zeros(21, bool), [0, 0, 10, 10])
    shown = labelled_hand()
    assert scored_hands(Sample(np.zeros((8, 8, 3), np.uint8), [hidden, shown])) == [shown]


def test_flags_take_precedence_over_the_folder_and_may_not_clash(exported_models, tmp_path):
    other = tmp_path / LANDMARKS_FILE
    other.write_bytes((exported_models / LANDMARKS_FILE).read_bytes())
    files = resolve_models(ModelNames(landmarks=other, models=exported_models), tmp_path)
    assert files.landmarks == other and files.detector.parent == exported_models
    with pytest.raises(InputError, match="both name the landmarks model"):
        resolve_models(ModelNames(model=other, landmarks=other), tmp_path)
    with pytest.raises(InputError, match="no model given"):
        resolve_models(ModelNames(), tmp_path)


def test_open_data_limits_each_dataset_and_needs_one():
    (data,) = open_data(["synth-crops:3:1"], limit=2)
    assert (data.spec, data.count, len(data.dataset)) == ("synth-crops:3:1", 2, 3)
    assert len(list(read_samples(data))) == 2
    with pytest.raises(InputError, match="no dataset given"):
        open_data([], 0)


def test_evaluate_with_a_landmark_file_only(exported_models, tmp_path):
    config = EvalConfig(models=ModelFiles(landmarks=exported_models / LANDMARKS_FILE, detector=None),
                        data=["synth-crops:2:5"], out=tmp_path / "out")
    report = evaluate(config)
    assert report["landmarks"]["hands"] == 2 and "detector" not in report and "pipeline" not in report
    assert json.loads((tmp_path / "out" / "report.json").read_text()) == report
    assert (tmp_path / "out" / "pck_curve.png").is_file()


def test_evaluate_on_hand_free_photos_reports_the_pipelines_false_hands(exported_models, tmp_path):
    photos = tmp_path / "photos"
    photos.mkdir()
    rng = np.random.default_rng(0)
    for i in range(40):  # enough for every split (training/datasets/backgrounds.py)
        cv2.imwrite(str(photos / f"bg{i}.jpg"), rng.integers(0, 255, (30, 40, 3), dtype=np.uint8))
    both = ModelFiles(landmarks=exported_models / LANDMARKS_FILE, detector=exported_models / DETECTOR_FILE)
    report = evaluate(EvalConfig(models=both, data=[f"backgrounds:{photos}:test"], out=tmp_path / "out"))
    assert "landmarks" not in report and report["pipeline"]["hands"] == 0
    assert report["pipeline"]["frames"] == report["samples"] >= 1
    assert 0.0 <= report["pipeline"]["frames_with_false_hand"] <= 1.0
    with pytest.raises(InputError, match="no labelled hand"):
        evaluate(EvalConfig(models=ModelFiles(landmarks=both.landmarks, detector=None),
                            data=[f"backgrounds:{photos}:test"], out=tmp_path / "out2"))
