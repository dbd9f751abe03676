"""benchmarks/peer_faithfulness.py: it skips cleanly without the official package, and its
frame matching and figures are right on made-up results."""

import sys

import numpy as np
import pytest

from benchmarks import peer_faithfulness as faithfulness


def hand(offset=(0.0, 0.0), label="Left", size=100.0):
    points = np.stack([np.linspace(0, size, 21), np.linspace(0, size, 21) ** 2 / size], axis=1) + offset
    return {"landmarks": points.tolist(), "label": label, "score": 0.9}


def test_skips_without_the_official_package(monkeypatch, capsys):
    monkeypatch.delenv(faithfulness.OFFICIAL_ENV, raising=False)
    assert faithfulness.main([]) == 0
    assert "skipped" in capsys.readouterr().err
    assert faithfulness.main(["--official-python", sys.executable]) == 0   # this python has no mediapipe
    assert "cannot import mediapipe" in capsys.readouterr().err


def test_a_frame_with_the_same_hands_and_their_distance():
    same, pairs = faithfulness.match_frame([hand(), hand((300, 0), "Right")],
                                           [hand((301, 0), "Right"), hand((0, 2))])
    assert same
    assert sorted(round(d, 4) for d, _ in pairs) == [0.01, 0.02]
    assert all(agrees for _, agrees in pairs)


def test_missing_extra_and_far_hands_are_not_the_same():
    assert not faithfulness.match_frame([hand()], [])[0]
    assert not faithfulness.match_frame([], [hand()])[0]
    same, pairs = faithfulness.match_frame([hand()], [hand((80, 80))])    # too far to be that hand
    assert not same and pairs == []
    assert faithfulness.match_frame([], [])[0]


def test_summary_counts_frames_hands_and_handedness():
    official = [[hand()], [hand(), hand((300, 0))], []]
    ours = [[hand((0, 1), "Right")], [hand()], []]
    figures = faithfulness.summarise(official, ours)
    assert figures["frames"] == 3 and figures["official_hands"] == 3 and figures["our_hands"] == 2
    assert figures["same_hands"] == pytest.approx(2 / 3)
    assert figures["mean_distance"] == pytest.approx(0.005)
    assert figures["handedness_agreement"] == pytest.approx(0.5)
