"""Tracking mode of HandPipeline: landmarks -> next box, when the detector runs, lost hands, stable ids."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from runtime import camera
from runtime.pipeline_choice import make_pipeline
from runtime.boxes import box_iou, hand_box
from runtime.peer.pipeline import PeerPipeline
from runtime.pipeline import DEFAULT_DETECTION_INTERVAL, DEFAULT_REFINE, DEFAULT_TRACKING_CROP, HandPipeline
from runtime.results import STAGES, Hand
from runtime.stabilizer import BoxStabilizer
from runtime.detector import Detection
from runtime.model_info import TRACKING_CONFIDENCE
from runtime.tracking import (BoxRules, HandTracker, Track, confident_landmark_box, is_same_hand,
                              turned_landmark_box)

REPO = Path(__file__).resolve().parent.parent


def landmarks_to_box(landmarks, frame_size=None):
    return confident_landmark_box(landmarks, 0.1, frame_size)


def _landmarks(xy, confidence=0.9):
    xy = np.asarray(xy, np.float32).reshape(-1, 2)
    return np.column_stack([xy, np.full(len(xy), confidence, np.float32)])


def test_landmarks_box_is_grown_by_ten_percent_on_each_side():
    xy = np.random.default_rng(0).uniform([100, 50], [200, 250], (21, 2))
    xy[0], xy[1] = (100, 50), (200, 250)                      # box 100 x 200
    box = landmarks_to_box(_landmarks(xy))
    np.testing.assert_allclose(box, [90, 30, 210, 270], atol=1e-4)
    assert box.dtype == np.float32 and box.shape == (4,)


def test_landmarks_box_leaves_out_unconfident_points_when_enough_remain():
    points = _landmarks(np.random.default_rng(1).uniform(100, 200, (21, 2)))
    points[:2, :2] = (100, 100), (200, 200)
    points[5] = (600, 400, 0.05)                              # a stray, unconfident fingertip
    np.testing.assert_allclose(landmarks_to_box(points), [90, 90, 210, 210], atol=1e-4)
    points[:, 2] = 0.05                                       # nothing confident: all points count
    assert landmarks_to_box(points)[2] == pytest.approx(600 + 0.1 * 500)
    points[:5, 2] = 0.9                                       # 5 confident points are too few (MIN_KEYPOINTS 6)
    assert landmarks_to_box(points)[2] == pytest.approx(600 + 0.1 * 500)


def test_landmarks_box_is_clipped_to_the_frame_and_none_outside():
    points = _landmarks([[-40, 10], [60, 90]])
    np.testing.assert_allclose(landmarks_to_box(points, frame_size=(50, 80)), [-0.5, 2, 49.5, 79.5])
    assert landmarks_to_box(_landmarks([[-90, 10], [-40, 90]]), frame_size=(50, 80)) is None


def test_same_hand_by_overlap_or_centre():
    followed = np.array([[100, 100, 200, 200]], np.float32)
    assert is_same_hand(np.array([110, 105, 205, 210], np.float32), followed)      # IoU > 0.5
    assert is_same_hand(np.array([150, 150, 240, 240], np.float32), followed)      # IoU 0.16, centre inside
    assert not is_same_hand(np.array([150, 150, 300, 300], np.float32), followed)  # IoU 0.14, centre outside
    assert not is_same_hand(np.array([110, 105, 205, 210], np.float32), np.zeros((0, 4)))


def test_detections_of_followed_hands_are_ignored():
    tracker = HandTracker(BoxRules(margin=0.1), max_hands=3, confidence=TRACKING_CONFIDENCE)
    tracker.followed = [Track(7, np.array([100, 100, 200, 200], np.float32), 0.9, followed=True)]
    boxes = np.array([[105, 100, 205, 200], [150, 150, 240, 240], [400, 50, 480, 150], [0, 0, 40, 40]], np.float32)
    detections = [Detection(box, score) for box, score in zip(boxes, [0.95, 0.9, 0.8, 0.7])]
    tracks = tracker.regions(detections)
    np.testing.assert_array_equal([t.region for t in tracks], [[100, 100, 200, 200], [400, 50, 480, 150], [0, 0, 40, 40]])
    assert [t.score for t in tracks] == pytest.approx([0.9, 0.8, 0.7])
    assert [t.track_id for t in tracks] == [7, None, None] and [t.followed for t in tracks] == [True, False, False]
    tracker.max_hands = 2                                     # room for one new hand only
    assert [t.track_id for t in tracker.regions(detections)] == [7, None]
    assert [t.track_id for t in tracker.number(tracker.regions(detections))] == [7, 1]


def test_follow_drops_lost_and_duplicate_hands_and_keeps_detected_ones():
    tracker = HandTracker(BoxRules(margin=0.1), max_hands=4, confidence=0.5)
    xy = np.random.default_rng(2).uniform(100, 200, (21, 2))

    def hand(track_id, confidence, shift=0.0):
        return Hand(np.zeros(4, np.float32), 0.9, track_id, _landmarks(xy + shift, confidence))

    hands = [hand(1, 0.8), hand(2, 0.8, shift=3.0), hand(3, 0.3, shift=300.0), hand(4, 0.3, shift=600.0)]
    tracks = [Track(h.track_id, h.box, h.score, followed=k < 3) for k, h in enumerate(hands)]
    reported = tracker.follow(tracks, hands, [0.8, 0.8, 0.3, 0.3], frame_size=(1000, 1000))
    assert [h.track_id for h in reported] == [1, 4]       # 2 duplicates 1, 3 is lost, 4 was just detected
    assert [t.track_id for t in tracker.followed] == [1]  # 4 is reported but not confident enough to follow
    np.testing.assert_allclose(tracker.followed[0].region, landmarks_to_box(hands[0].landmarks))


def test_a_followed_hand_is_kept_down_to_the_follow_confidence_a_new_one_needs_more():
    """Hysteresis: presence 0.2 keeps a followed hand at follow_confidence 0.1 but does not
    let a new detection be followed or (rules that need sure detections) reported."""
    rules = BoxRules(margin=0.1, report_unsure_detections=False)
    tracker = HandTracker(rules, max_hands=4, confidence=0.5, follow_confidence=0.1)
    xy = np.random.default_rng(3).uniform(100, 200, (21, 2))
    hands = [Hand(np.zeros(4, np.float32), 0.9, k + 1, _landmarks(xy + 300.0 * k, 0.9)) for k in range(3)]
    tracks = [Track(1, hands[0].box, 0.9, followed=True), Track(2, hands[1].box, 0.9, followed=False),
              Track(3, hands[2].box, 0.9, followed=True)]
    reported = tracker.follow(tracks, hands, [0.2, 0.2, 0.05], frame_size=(1000, 1000))
    assert [h.track_id for h in reported] == [1] and [t.track_id for t in tracker.followed] == [1]
    assert HandTracker(rules, 2, confidence=0.3, follow_confidence=0.6).follow_confidence == 0.3
    assert HandTracker(rules, 2, confidence=0.3).follow_confidence == 0.3
    tracker.follow_confidence = 0.25                          # the 0.2 hand is now lost
    assert tracker.follow(tracks[:1], hands[:1], [0.2], frame_size=(1000, 1000)) == []
    tracker.follow_confidence = None
    assert tracker.follow_confidence == 0.5


def test_with_a_hand_followed_the_detector_is_due_on_every_interval_th_frame():
    """None followed: every frame; some followed: every third; max_hands followed: never, and
    when one of them is lost after a long while, at once."""
    tracker = HandTracker(BoxRules(margin=0.1), max_hands=2, confidence=0.5, detection_interval=3)
    hand = Track(1, np.array([100, 100, 200, 200], np.float32), 0.9, followed=True)
    assert [tracker.detection_due() for _ in range(3)] == [True, True, True]
    tracker.followed = [hand]
    assert [tracker.detection_due() for _ in range(7)] == [False, False, True, False, False, True, False]
    tracker.followed = [hand, replace(hand, track_id=2)]
    assert [tracker.detection_due() for _ in range(4)] == [False] * 4
    tracker.followed = [hand]
    assert tracker.detection_due()
    tracker.reset()
    assert tracker.detection_due()
    every_frame = HandTracker(BoxRules(margin=0.1), max_hands=2, confidence=0.5)
    every_frame.followed = [hand]
    assert every_frame.detection_interval == 1 and all(every_frame.detection_due() for _ in range(4))
    with pytest.raises(ValueError, match="detection_interval"):
        HandTracker(BoxRules(margin=0.1), max_hands=2, confidence=0.5, detection_interval=0)


def test_stabilizer_continues_the_track_it_is_told():
    stabilizer = BoxStabilizer()
    first = stabilizer.update([[0, 0, 10, 10], [50, 50, 60, 60]], [1, 1])
    moved = stabilizer.update([[80, 80, 90, 90], [0, 0, 10, 10]], [1, 1], track_ids=[first[0].track_id, None])
    assert [s.track_id for s in moved] == [first[0].track_id, first[1].track_id + 1]
    with pytest.raises(ValueError, match="live tracks"):
        stabilizer.update([[0, 0, 10, 10]], [1], track_ids=[99])


class InferSpy:
    """Counts the network runs of one pipeline stage (wraps stage.infer: pipeline.detector or
    pipeline.estimator)."""

    def __init__(self, stage):
        self.calls, self._infer = 0, stage.infer
        stage.infer = self

    def __call__(self, tensor):
        self.calls += 1
        return self._infer(tensor)


@pytest.fixture(scope="module")
def demo_frames():
    """The first 6 frames of the demo clip (one hand moving smoothly) with their true labels."""
    from runtime.sources import DemoSource
    return list(DemoSource(6).samples())


def _followed(exported_models, **kwargs):
    """Random weights: threshold 0 makes the detector report hands, confidence 0 keeps them followed."""
    return HandPipeline(exported_models, detection_threshold=0.0, max_hands=1, tracking_confidence=0.0, **kwargs)


def test_detector_runs_only_until_the_hand_is_followed(exported_models, demo_frames):
    pipeline = _followed(exported_models)
    spy = InferSpy(pipeline.detector)
    results = [pipeline.process(sample.image) for sample in demo_frames]
    assert spy.calls == 1 and results[0].time_ms["detector_model"] > 0
    for result in results:
        assert set(result.time_ms) == set(STAGES) and len(result.hands) == 1
    for result in results[1:]:
        assert result.time_ms["detector"] == 0.0 and result.time_ms["detector_model"] == 0.0
        assert result.time_ms["landmark_model"] > 0
    assert len({r.hands[0].track_id for r in results}) == 1


@pytest.mark.parametrize("interval, calls", [(1, 6), (3, 2)])
def test_room_for_a_second_hand_is_looked_at_every_interval_th_frame(exported_models, demo_frames, interval, calls):
    """max_hands 2 and one hand on the demo clip: the detector runs on frames 0 and 3 of 6 at
    interval 3, on every frame at interval 1. After the first frame the random-weights
    detector reports nothing (threshold above every score), as when the one hand in view is
    followed and no second appears; otherwise its boxes of random quality could start a
    second track and fill max_hands."""
    pipeline = HandPipeline(exported_models, detection_threshold=0.0, max_hands=2, tracking_confidence=0.0,
                            detection_interval=interval)
    pipeline.detector.max_detections = 1
    spy = InferSpy(pipeline.detector)
    results = [pipeline.process(demo_frames[0].image)]
    pipeline.detector.score_threshold = 1.1
    results += [pipeline.process(sample.image) for sample in demo_frames[1:]]
    assert spy.calls == calls and all(r.hands for r in results)
    assert [r.time_ms["detector_model"] > 0 for r in results][:4] == [True, interval == 1, interval == 1, True]


def test_detection_interval_is_one_flag_for_cli_and_api(exported_models):
    parser = camera.build_parser()
    assert parser.parse_args([]).detection_interval is None
    assert parser.parse_args(["--detection-interval", "5"]).detection_interval == 5
    with pytest.raises(SystemExit):
        parser.parse_args(["--detection-interval", "0"])
    default = make_pipeline("fasthand", str(exported_models))
    assert default.tracker.detection_interval == DEFAULT_DETECTION_INTERVAL
    assert default.describe().detection_interval == DEFAULT_DETECTION_INTERVAL
    chosen = make_pipeline("fasthand", str(exported_models), detection_interval=5)
    assert chosen.tracker.detection_interval == 5
    assert chosen.describe().mode_text() == "tracking, detector every 5th frame while a hand is followed"
    assert make_pipeline("fasthand", str(exported_models), detection_interval=1).describe().mode_text() == "tracking"
    assert make_pipeline("fasthand", str(exported_models), tracking=False).describe().mode_text() == \
        "detector on every frame"


def test_next_box_comes_from_the_landmarks(exported_models, demo_frames):
    pipeline = _followed(exported_models, stabilize=False, tracking_crop="box")
    previous = pipeline.process(demo_frames[0].image)
    height, width = demo_frames[0].image.shape[:2]
    for sample in demo_frames[1:]:
        expected = landmarks_to_box(previous.hands[0].landmarks, (width, height))
        previous = pipeline.process(sample.image)
        np.testing.assert_allclose(previous.hands[0].box, expected, atol=1e-4)


def test_a_hand_below_the_confidence_is_lost_and_the_detector_runs_again(exported_models, demo_frames):
    pipeline = _followed(exported_models)
    spy = InferSpy(pipeline.detector)
    first = pipeline.process(demo_frames[0].image)
    assert pipeline.process(demo_frames[1].image).hands and spy.calls == 1
    confidence = float(first.hands[0].landmarks[:, 2].mean())
    pipeline.tracker.confidence = min(1.0, confidence + 0.2)  # the random network's output no longer counts
    lost = pipeline.process(demo_frames[2].image)
    assert lost.hands == [] and spy.calls == 1                # dropped in the frame it was lost in
    again = pipeline.process(demo_frames[3].image)
    assert spy.calls == 2 and again.time_ms["detector_model"] > 0
    assert len(again.hands) == 1                              # a detected hand is reported, not followed
    pipeline.process(demo_frames[4].image)
    assert spy.calls == 3


def test_without_tracking_the_detector_runs_on_every_frame(exported_models, demo_frames):
    pipeline = _followed(exported_models, tracking=False)
    spy = InferSpy(pipeline.detector)
    results = [pipeline.process(sample.image) for sample in demo_frames]
    assert spy.calls == len(demo_frames) and not pipeline.tracking
    assert all(r.time_ms["detector_model"] > 0 for r in results)


def test_reset_and_new_frame_sizes_restart_detection(exported_models, demo_frames):
    pipeline = _followed(exported_models)
    spy = InferSpy(pipeline.detector)
    pipeline.process(demo_frames[0].image)
    pipeline.reset()
    pipeline.process(demo_frames[1].image)
    assert spy.calls == 2
    result = pipeline.process(demo_frames[2].image[:240, :320])
    assert spy.calls == 3
    box = result.hands[0].box
    assert -0.5 <= box[0] <= box[2] <= 319.5 and -0.5 <= box[1] <= box[3] <= 239.5


def test_process_with_boxes_forgets_the_followed_hands(exported_models, demo_frames):
    pipeline = _followed(exported_models)
    spy = InferSpy(pipeline.detector)
    pipeline.process(demo_frames[0].image)
    given = pipeline.process_with_boxes(demo_frames[1].image, [demo_frames[1].hands[0].box])
    assert given.time_ms["detector"] == given.time_ms["detector_model"] == 0.0 and spy.calls == 1
    pipeline.process(demo_frames[2].image)
    assert spy.calls == 2


def test_cli_and_backends_share_one_tracking_flag(exported_models):
    parser = camera.build_parser()
    assert parser.parse_args([]).tracking is True
    assert parser.parse_args(["--no-tracking"]).tracking is False
    assert "--no-tracking" in parser.format_help()
    assert make_pipeline("fasthand", str(exported_models)).tracking
    assert not make_pipeline("fasthand", str(exported_models), tracking=False).tracking
    with pytest.raises(ValueError, match="tracking_confidence"):
        HandPipeline(exported_models, tracking_confidence=1.5)


@pytest.fixture(scope="module")
def trained_models(tmp_path_factory):
    """The shipped weights (models/weights/*.pt) exported to ONNX; skipped when absent."""
    weights = REPO / "models" / "weights"
    kinds = {kind: sorted(weights.glob(f"{kind}-*.pt")) for kind in ("detector", "landmarks")}
    if not all(kinds.values()):
        pytest.skip(f"no shipped weights in {weights}")
    pytest.importorskip("torch")
    from export.exporter import ExportSettings, export_all

    out = tmp_path_factory.mktemp("trained_exports")
    export_all(ExportSettings(out=out, weights_dir=weights, parity_count=1))
    return out


def test_shipped_weights_follow_the_demo_hand_and_lose_it_on_a_blank_frame(trained_models, demo_frames):
    pipeline = HandPipeline(trained_models, max_hands=1)
    if pipeline.weights_warnings:
        pytest.skip("the shipped weights did not load")
    spy = InferSpy(pipeline.detector)
    results = [pipeline.process(sample.image) for sample in demo_frames]
    assert spy.calls == 1 and all(len(r.hands) == 1 for r in results)
    assert len({r.hands[0].track_id for r in results}) == 1
    for result, sample in zip(results, demo_frames):
        hand = result.hands[0]
        assert hand.landmarks[:, 2].mean() >= TRACKING_CONFIDENCE
        assert box_iou(hand.box, sample.hands[0].box)[0, 0] > 0.3
    blank = np.full_like(demo_frames[0].image, 128)
    assert pipeline.process(blank).hands == [] and spy.calls == 1
    assert pipeline.process(blank).time_ms["detector_model"] > 0 and spy.calls == 2


def test_the_rotated_tracking_crop_follows_turned_boxes(exported_models, demo_frames):
    pipeline = _followed(exported_models, stabilize=False, tracking_crop="rotated")
    spy = InferSpy(pipeline.detector)
    height, width = demo_frames[0].image.shape[:2]
    previous = pipeline.process(demo_frames[0].image)
    for sample in demo_frames[1:]:
        region = turned_landmark_box(previous.hands[0].landmarks, pipeline.landmark_session.info.box_margin,
                                     (width, height))
        previous = pipeline.process(sample.image)
        np.testing.assert_allclose(previous.hands[0].box, hand_box(region.bounds().reshape(2, 2), 0.0, (width, height)),
                                   atol=1e-3)
    assert spy.calls == 1 and len({h.track_id for h in previous.hands}) == 1


def test_tracking_crop_is_one_flag_for_cli_and_api(exported_models):
    parser = camera.build_parser()
    assert parser.parse_args([]).tracking_crop == DEFAULT_TRACKING_CROP
    assert parser.parse_args(["--tracking-crop", "rotated"]).tracking_crop == "rotated"
    assert make_pipeline("fasthand", str(exported_models), tracking_crop="rotated").tracking_crop == "rotated"
    with pytest.raises(ValueError, match="tracking_crop"):
        HandPipeline(exported_models, tracking_crop="sideways")


def test_a_new_detection_gets_a_second_pass_on_the_crop_its_landmarks_frame(exported_models, demo_frames):
    refining = _followed(exported_models, stabilize=False, tracking_crop="box")
    single = _followed(exported_models, stabilize=False, tracking_crop="box", refine=False)
    spies = InferSpy(refining.estimator), InferSpy(single.estimator)
    frame = demo_frames[0].image
    height, width = frame.shape[:2]
    first = single.process(frame).hands[0]
    refined = refining.process(frame).hands[0]
    np.testing.assert_allclose(refined.box, landmarks_to_box(first.landmarks, (width, height)), atol=1e-4)
    assert (spies[0].calls, spies[1].calls) == (2, 1)
    followed = refining.process(demo_frames[1].image)
    single.process(demo_frames[1].image)
    assert (spies[0].calls, spies[1].calls) == (3, 2) and followed.hands[0].track_id == refined.track_id


def test_refine_is_one_flag_for_cli_and_api(exported_models):
    parser = camera.build_parser()
    assert parser.parse_args([]).refine is DEFAULT_REFINE is True
    assert parser.parse_args(["--no-refine"]).refine is False
    assert make_pipeline("fasthand", str(exported_models), refine=False).refine is False
    assert PeerPipeline.refine is False  # the peers stay as MediaPipe runs them
