"""Golden values: our peer with the official model set against what the official MediaPipe
Hands (mediapipe 0.10.14, ``mp.solutions.hands.Hands(static_image_mode=True)``) found on
the rendered frames of the demo sequence (seed 0; the same pixels as before the shipped clip's
compression), recorded in tests/fixtures/mediapipe_golden.json by
``benchmarks/peer_faithfulness.py --golden``. Skips without the official files or LiteRT."""

import json
from pathlib import Path

import numpy as np
import pytest

from benchmarks.peer_faithfulness import golden_frames_of

GOLDEN = Path(__file__).resolve().parent / "fixtures" / "mediapipe_golden.json"
SWAP = {"Left": "Right", "Right": "Left"}


def box_size(points: np.ndarray) -> float:
    return float(max(np.ptp(points[:, 0]), np.ptp(points[:, 1])))


@pytest.fixture(scope="module")
def golden_frames():
    golden = json.loads(GOLDEN.read_text())
    indices = [frame["index"] for frame in golden["frames"]]
    return list(zip(golden_frames_of(indices), golden["frames"]))


def test_golden_fixture_covers_hands_and_a_rejected_palm():
    frames = json.loads(GOLDEN.read_text())["frames"]
    assert sum(len(f["hands"]) for f in frames) >= 2
    assert any(f["palms"] and not f["hands"] for f in frames)   # a palm whose landmarks MediaPipe rejected


def test_palms_match_the_official_detections(peer_dir, golden_frames):
    from runtime.peer.pipeline import PeerPipeline
    detector = PeerPipeline(peer_dir, model="mediapipe").detector
    for frame, golden in golden_frames:
        palms = detector.detect(frame)
        assert len(palms) == len(golden["palms"])
        for palm, expected in zip(palms, golden["palms"]):
            side = expected["box"][2] - expected["box"][0]
            np.testing.assert_allclose(palm.box, expected["box"], atol=0.01 * side)
            np.testing.assert_allclose(palm.keypoints, expected["keypoints"], atol=0.01 * side)
            assert palm.score == pytest.approx(expected["score"], abs=0.01)


def test_hands_match_the_official_landmarks_and_handedness(peer_dir, golden_frames):
    from runtime.peer.pipeline import PeerPipeline
    pipeline = PeerPipeline(peer_dir, model="mediapipe", tracking=False)
    for frame, golden in golden_frames:
        hands = pipeline.process(frame).hands
        assert len(hands) == len(golden["hands"])
        for hand, expected in zip(hands, golden["hands"]):
            reference = np.asarray(expected["landmarks"])
            distance = np.linalg.norm(hand.landmarks[:, :2] - reference, axis=1).mean() / box_size(reference)
            assert distance < 0.01
            assert hand.handedness.label == SWAP[expected["label"]]
            assert hand.handedness.score == pytest.approx(expected["score"], abs=0.01)
