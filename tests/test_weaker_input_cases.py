"""Issue 14 weaker cases: a truncated video is reported, a resume state is not weights,
evaluate names the user's file when --landmarks gets detector weights."""

import logging

import cv2
import numpy as np
import pytest

from runtime.sources import VideoSource


def test_a_truncated_video_is_reported(tmp_path, caplog):
    clip = tmp_path / "clip.mkv"
    writer = cv2.VideoWriter(str(clip), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (64, 48))
    for k in range(20):
        writer.write(np.full((48, 64, 3), 10 * k, np.uint8))
    writer.release()
    data = clip.read_bytes()
    clip.write_bytes(data[: len(data) // 2])                      # cut mid-file; the header announces 20
    with caplog.at_level(logging.WARNING, logger="fasthand"), VideoSource(clip) as video:
        frames = list(video)
    announced = cv2.VideoCapture(str(clip)).get(cv2.CAP_PROP_FRAME_COUNT)
    if len(frames) >= 0.9 * announced:
        pytest.skip(f"this OpenCV build reads {len(frames)} of {announced:.0f} frames of the cut file")
    assert "truncated or damaged" in caplog.text


def test_a_training_resume_state_is_named_as_such(tmp_path):
    torch = pytest.importorskip("torch")
    from models.checkpoint import CheckpointError, load_weights

    state = tmp_path / "checkpoint.pt"
    torch.save({"model": {}, "rng": np.random.default_rng(0).bit_generator.state}, state)
    with pytest.raises(CheckpointError, match="resume state, not a weights file"):
        load_weights(state)


def test_evaluate_names_the_users_file_for_weights_of_the_other_kind(tmp_path):
    pytest.importorskip("torch")
    from models.checkpoint import save_weights
    from models.registry import build_model
    from runtime.errors import InputError
    from training.evaluation.model_files import onnx_path

    weights = save_weights(tmp_path / "detector-x.pt", build_model("detector"), "detector", {})
    with pytest.raises(InputError, match=r"--landmarks .*detector-x.pt holds detector weights.*--detector"):
        onnx_path("landmarks", weights, tmp_path / "scratch")
