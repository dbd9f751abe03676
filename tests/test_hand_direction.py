"""Which way labelled hands point, and the figures given per direction."""

import numpy as np
import pytest

from runtime.detector import Detection
from training import metrics
from training.evaluation.detections import DetectionRecords, detector_report
from training.hand_direction import hand_direction
from training.sample import HandAnnotation, Sample


def pointing(dx, dy, wrist=(100.0, 100.0), visible=True):
    """A hand whose middle MCP lies (dx, dy) pixels from its wrist (image y points down)."""
    keypoints = np.tile(np.asarray(wrist, np.float64), (21, 1))
    keypoints[9] += (dx, dy)
    seen = np.ones(21, bool)
    seen[0] = visible
    box = np.array([*np.minimum(keypoints[0], keypoints[9]) - 20, *np.maximum(keypoints[0], keypoints[9]) + 20])
    return HandAnnotation(keypoints, seen, box)


@pytest.mark.parametrize("dx, dy, expected", [(0, -50, "up"), (30, -40, "up"), (-50, -45, "sideways"),
                                              (60, 10, "sideways"), (-40, 30, "sideways"), (10, 60, "down"),
                                              (0, 0, "unknown")])
def test_direction_is_that_of_the_wrist_to_middle_knuckle(dx, dy, expected):
    assert hand_direction(pointing(dx, dy)) == expected


def test_direction_needs_the_wrist_and_the_knuckle_seen():
    assert hand_direction(pointing(0, -50, visible=False)) == "unknown"


def test_found_truths_follow_the_matching_of_recall_and_ap():
    truths = [np.array([[0, 0, 10, 10], [20, 20, 30, 30]], np.float64), np.zeros((0, 4))]
    detections = [np.array([[0, 0, 10, 10, 0.9], [1, 1, 11, 11, 0.8], [20, 20, 30, 30, 0.3]]),
                  np.array([[5, 5, 9, 9, 0.7]])]
    found = metrics.found_truths(detections, truths, 0.5)
    assert [f.tolist() for f in found] == [[True, False], []]
    assert metrics.recall_at(detections, truths, 0.5) == 0.5
    assert [f.tolist() for f in metrics.found_truths(detections, truths, 0.2)] == [[True, True], []]
    scores, hits, total = metrics.match_detections(detections, truths)
    assert scores.tolist() == [0.9, 0.8, 0.3, 0.7] and hits.tolist() == [True, False, True, False] and total == 2


def test_detector_report_gives_recall_per_direction():
    up, down = pointing(0, -60), pointing(0, 60, wrist=(300.0, 100.0))
    records = DetectionRecords()
    records.add([Detection(up.box.astype(np.float32), 0.9)], Sample(np.zeros((400, 400, 3), np.uint8), [up, down]))
    records.add([], Sample(np.zeros((400, 400, 3), np.uint8), [pointing(70, 0)]))
    report = detector_report(records, 0.5)
    assert report["recall_by_direction@score0.5"] == {"up": {"hands": 1, "recall": 1.0},
                                                      "sideways": {"hands": 1, "recall": 0.0},
                                                      "down": {"hands": 1, "recall": 0.0}}
