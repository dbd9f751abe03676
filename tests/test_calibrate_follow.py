"""training.calibrate_follow: the follow confidence chosen on video against a reference pipeline."""

import json

import cv2
import numpy as np
import pytest

from models.checkpoint import read_checkpoint, save_weights
from models.landmark_net import LandmarkNet
from training.calibrate_follow import agreement, candidates, main, scores

TINY = dict(stem_channels=8, low_channels=8, middle_channels=[8, 8, 8], high_channels=[8, 16],
            decoder_channels=[8, 8, 8], repeats=1)


def _hand(x: float) -> np.ndarray:
    """(21, 2) landmarks of a hand about 50 px wide at x."""
    return np.column_stack([np.linspace(x, x + 50, 21), np.linspace(100, 150, 21)])


def test_hands_on_the_reference_are_counted_once_per_reference_hand():
    references = [[_hand(0)], [_hand(0)], [], [_hand(0), _hand(300)]]
    reported = [[_hand(2)],              # on
                [_hand(1), _hand(3)],    # one on, the second on the same hand is off
                [_hand(0)],              # no reference hand: off
                [_hand(301)]]            # on the second reference hand; the first is missed
    counts = agreement(reported, references)
    assert counts == {"on": 3, "off": 2, "reference_hands": 4}
    figures = scores(counts)
    assert figures["precision"] == pytest.approx(3 / 5) and figures["recall"] == pytest.approx(3 / 4)
    assert figures["f1"] == pytest.approx(2 / 3)
    assert scores({"on": 0, "off": 0, "reference_hands": 4}) == {"on": 0, "off": 0, "reference_hands": 4,
                                                                 "precision": None, "recall": 0.0, "f1": 0.0}


def test_candidates_lie_below_the_tracking_confidence_and_end_with_it():
    assert candidates(0.55) == [0.01, 0.02, 0.03, 0.05, 0.1, 0.2, 0.3, 0.55]
    assert candidates(0.03) == [0.01, 0.02, 0.03]


@pytest.fixture
def clip(tmp_path):
    """A 6-frame video of the demo clip."""
    from runtime.sources import DemoSource

    path = tmp_path / "clip.avi"
    frames = [s.image for s in DemoSource(6).samples()]
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30, frames[0].shape[1::-1])
    for frame in frames:
        writer.write(frame)
    writer.release()
    return path


def test_the_choice_is_written_into_the_landmarks_weights_beside_their_other_thresholds(exported_models, clip,
                                                                                        tmp_path):
    weights = save_weights(tmp_path / "lm.pt", LandmarkNet(**TINY), "landmarks",
                           {"operating_point": {"tracking_confidence": 0.4}})
    report_file = tmp_path / "follow.json"
    assert main(["--exports", str(exported_models), "--clips", str(clip), "--reference", "fasthand",
                 "--max-frames", "4", "--write-weights", str(weights), "--json", str(report_file)]) == 0
    report = json.loads(report_file.read_text())
    assert report["clips"] == {str(clip): 4} and report["reference"] == "fasthand"
    assert [t["follow_confidence"] for t in report["tried"]] == candidates(report["tracking_confidence"])
    point = read_checkpoint(weights, mmap=True)["meta"]["operating_point"]
    assert point["tracking_confidence"] == 0.4
    assert point["follow_confidence"] == report["chosen"]["follow_confidence"]
    assert point["follow_calibrated_on"]["reference"] == "fasthand"


def test_bad_input_is_refused_with_a_reason(exported_models, tmp_path, capsys):
    assert main(["--exports", str(exported_models), "--clips", str(tmp_path / "none.mp4"), "--reference",
                 "fasthand"]) == 2
    assert "none.mp4" in capsys.readouterr().err
    assert main(["--exports", str(exported_models), "--clips", str(tmp_path / "none.mp4"),
                 "--write-weights", str(tmp_path / "missing.pt")]) == 2
    assert "missing.pt does not exist" in capsys.readouterr().err
