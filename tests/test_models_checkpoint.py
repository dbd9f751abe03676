"""fasthand-weights-v1 checkpoints: round trip, newest file, and each bad-file error."""

import os
import time

import pytest
import torch

from models import DetectorNet, LandmarkNet
from models.checkpoint import CheckpointError, load_weights, newest_weights, save_weights

SMALL_LANDMARKS = {"middle_channels": [32, 48, 64], "high_channels": [48, 64],
                   "decoder_channels": [32, 16, 16], "repeats": 1}


@pytest.fixture
def landmark_file(tmp_path):
    torch.manual_seed(0)
    model = LandmarkNet(**SMALL_LANDMARKS).eval()
    path = save_weights(tmp_path / "landmarks_a.pt", model, "landmarks", {"data": "synthetic", "steps": 7})
    return model, path


def test_round_trip_restores_arch_weights_and_meta(landmark_file):
    model, path = landmark_file
    loaded, meta = load_weights(path, expected_kind="landmarks")
    assert meta == {"data": "synthetic", "steps": 7}
    assert loaded.arch == model.arch and not loaded.training
    for name, tensor in model.state_dict().items():
        restored = loaded.state_dict()[name]
        assert restored.dtype == tensor.dtype
        expected = tensor.half().to(tensor.dtype) if tensor.is_floating_point() else tensor
        torch.testing.assert_close(restored, expected, rtol=0, atol=0)
    payload = torch.load(path, weights_only=True)
    assert payload["format"] == "fasthand-weights-v1" and payload["kind"] == "landmarks"
    assert all(t.dtype == torch.float16 for t in payload["state_dict"].values() if t.is_floating_point())
    x = torch.rand(1, 3, 256, 256)
    with torch.no_grad():
        assert (loaded(x) - model(x)).abs().max() < 0.05 * model(x).abs().max()


def test_save_is_atomic_and_leaves_no_temporary_files(landmark_file, tmp_path):
    _, path = landmark_file
    assert sorted(os.listdir(tmp_path)) == [path.name]


def test_missing_file(tmp_path):
    with pytest.raises(CheckpointError, match="does not exist"):
        load_weights(tmp_path / "nope.pt")


def test_truncated_file(landmark_file):
    _, path = landmark_file
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match="truncated or corrupt"):
        load_weights(path)


def test_not_a_fasthand_file(tmp_path):
    path = tmp_path / "other.pt"
    torch.save({"weights": torch.zeros(3)}, path)
    with pytest.raises(CheckpointError, match="not a fasthand-weights-v1"):
        load_weights(path)


def test_other_kind(landmark_file):
    _, path = landmark_file
    with pytest.raises(CheckpointError, match="'detector' weights were asked for"):
        load_weights(path, expected_kind="detector")


def test_other_architecture_weights(landmark_file):
    _, path = landmark_file
    payload = torch.load(path, weights_only=True)
    payload["arch"]["high_channels"] = [48, 96]
    torch.save(payload, path)
    with pytest.raises(CheckpointError, match="another architecture"):
        load_weights(path)


def test_unknown_architecture_argument(landmark_file):
    _, path = landmark_file
    payload = torch.load(path, weights_only=True)
    payload["arch"]["attention_heads"] = 4
    torch.save(payload, path)
    with pytest.raises(CheckpointError, match="cannot build"):
        load_weights(path)


def test_save_refuses_a_model_of_another_kind(tmp_path):
    with pytest.raises(TypeError, match="DetectorNet"):
        save_weights(tmp_path / "x.pt", LandmarkNet(**SMALL_LANDMARKS), "detector", {})


def test_newest_weights_picks_the_newest_file_of_the_kind(tmp_path):
    assert newest_weights("landmarks", tmp_path) is None
    assert newest_weights("landmarks", tmp_path / "missing") is None
    old = save_weights(tmp_path / "old.pt", LandmarkNet(**SMALL_LANDMARKS), "landmarks", {})
    new = save_weights(tmp_path / "new.pt", LandmarkNet(**SMALL_LANDMARKS), "landmarks", {})
    det = save_weights(tmp_path / "det.pt", DetectorNet(width=0.35), "detector", {})
    now = time.time()
    os.utime(old, (now - 30, now - 30))
    os.utime(new, (now - 20, now - 20))
    os.utime(det, (now - 10, now - 10))
    assert newest_weights("landmarks", tmp_path) == new
    assert newest_weights("detector", tmp_path) == det
    (tmp_path / "broken.pt").write_bytes(b"not a checkpoint")
    with pytest.warns(UserWarning, match="skipping unusable"):
        assert newest_weights("landmarks", tmp_path) == new
