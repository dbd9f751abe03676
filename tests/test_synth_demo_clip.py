"""The demo clip writer: a clip the demo source reads back with the rendered labels."""

import numpy as np
import pytest

from runtime.sources import DemoSource
from training.synth.demo_clip import main
from training.synth.sequence import render_sequence


def test_written_clip_plays_as_the_demo_source_with_the_rendered_labels(tmp_path, capsys):
    assert main(["--out", str(tmp_path), "--frames", "4", "--seed", "3"]) == 0
    assert "demo.mp4" in capsys.readouterr().out
    rendered = list(render_sequence(4, seed=3, size=(640, 480)))
    played = list(DemoSource(4, folder=tmp_path).samples())
    assert len(played) == 4
    for got, want in zip(played, rendered):
        assert got.image.shape == want.image.shape
        assert np.abs(got.image.astype(int) - want.image.astype(int)).mean() < 6
        np.testing.assert_array_equal(got.hands[0].box, want.hands[0].box)
        np.testing.assert_array_equal(got.hands[0].keypoints, want.hands[0].keypoints)
        np.testing.assert_array_equal(got.hands[0].visible, want.hands[0].visible)
        assert got.hands[0].handedness == want.hands[0].handedness


def test_zero_frames_is_a_usage_error(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--out", str(tmp_path), "--frames", "0"])
    assert exit_info.value.code == 2
    assert "--frames must be >= 1" in capsys.readouterr().err
