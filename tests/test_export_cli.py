"""python -m export: clear errors with exit code 2 for bad input, no traceback."""

import subprocess
import sys
from pathlib import Path

import pytest
import torch

from export.__main__ import main
from models.checkpoint import save_weights
from models.landmark_net import LandmarkNet

REPO = Path(__file__).resolve().parent.parent


def run_main(capsys, *args):
    code = main(list(args))
    return code, capsys.readouterr().err


def test_missing_checkpoint(tmp_path, capsys):
    code, err = run_main(capsys, "--out", str(tmp_path / "out"), "--only", "landmarks",
                         "--landmarks-weights", str(tmp_path / "missing.pt"))
    assert code == 2 and "does not exist" in err


def test_truncated_checkpoint(tmp_path, capsys):
    path = save_weights(tmp_path / "lm.pt", LandmarkNet(), "landmarks", {})
    path.write_bytes(path.read_bytes()[:1000])
    code, err = run_main(capsys, "--out", str(tmp_path / "out"), "--only", "landmarks",
                         "--landmarks-weights", str(path))
    assert code == 2 and "truncated or corrupt" in err


def test_checkpoint_of_another_architecture(tmp_path, capsys):
    path = save_weights(tmp_path / "lm.pt", LandmarkNet(), "landmarks", {})
    payload = torch.load(path, weights_only=True)
    payload["arch"]["decoder_channels"] = [96, 48, 24]
    torch.save(payload, path)
    code, err = run_main(capsys, "--out", str(tmp_path / "out"), "--only", "landmarks",
                         "--landmarks-weights", str(path))
    assert code == 2 and "another architecture" in err


def test_checkpoint_of_another_kind(tmp_path, capsys):
    path = save_weights(tmp_path / "lm.pt", LandmarkNet(), "landmarks", {})
    code, err = run_main(capsys, "--out", str(tmp_path / "out"), "--only", "detector",
                         "--detector-weights", str(path))
    assert code == 2 and "'detector' weights were asked for" in err


def test_unwritable_output(tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    code, err = run_main(capsys, "--out", str(blocker / "out"))
    assert code == 2 and "cannot write to output folder" in err


@pytest.mark.parametrize("flag", ["--landmarks-weights", "--detector-weights"])
def test_cli_process_prints_no_traceback(tmp_path, flag):
    result = subprocess.run([sys.executable, "-m", "export", "--out", str(tmp_path), flag,
                             str(tmp_path / "missing.pt")], cwd=REPO, capture_output=True, text=True)
    assert result.returncode == 2
    assert "Traceback" not in result.stderr and "does not exist" in result.stderr
