"""``python -m training.train``: a tiny end-to-end run, and clear errors for bad input."""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from models.checkpoint import load_weights
from test_train_support import TINY_DETECTOR, TINY_LANDMARKS
from training.train import is_better, main

REPO = Path(__file__).resolve().parents[1]


def run_cli(args, timeout=120):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    return subprocess.run([sys.executable, "-m", "training.train", *args], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=timeout)


def test_tiny_landmark_run_writes_log_curves_checkpoint_and_weights(tmp_path):
    out = tmp_path / "run"
    result = run_cli(["landmarks", "--data", "synth-crops:24", "--val-size", "4", "--epoch-size", "8",
                      "--batch-size", "4", "--epochs", "2", "--arch", json.dumps(TINY_LANDMARKS),
                      "--workers", "0", "--log-every", "1", "--out", str(out)])
    assert result.returncode == 0, result.stderr
    rows = list(csv.DictReader((out / "log.csv").open()))
    assert [r["step"] for r in rows if r["train_loss"]] == ["1", "2", "3", "4"]
    assert [r["step"] for r in rows if r["val_metric"]] == ["2", "4"]
    assert all(0.0 <= float(r["val_metric"]) <= 1.0 for r in rows if r["val_metric"])
    assert (out / "curves.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "checkpoint.pt").is_file()
    assert not [p.name for p in out.iterdir() if p.name.endswith(".tmp")], "a temporary file was left behind"
    model, meta = load_weights(out / "landmarks.pt", expected_kind="landmarks")
    assert model.arch["stem_channels"] == 8
    assert meta["steps"] == 4 and meta["data"] == ["synth-crops:24"]
    assert "training.train landmarks" in meta["command"]
    assert meta["metrics"]["metric"] == "PCK@0.2" and "val_metric" in meta["metrics"]
    summary = json.loads(result.stdout.strip().splitlines()[-1])
    assert summary["steps"] == 4
    metrics = {int(r["step"]): float(r["val_metric"]) for r in rows if r["val_metric"]}
    best_step = max(metrics, key=lambda step: (metrics[step], -step))
    _, best_meta = load_weights(out / "landmarks-best.pt", expected_kind="landmarks")
    assert best_meta["steps"] == best_step == summary["best_step"]
    assert best_meta["metrics"]["val_metric"] == pytest.approx(metrics[best_step], abs=1e-5)


def test_tiny_detector_run_reports_ap(tmp_path):
    out = tmp_path / "det"
    code = main(["detector", "--data", "synth-frames:12", "--val-size", "4", "--batch-size", "4",
                 "--epochs", "1", "--arch", json.dumps(TINY_DETECTOR), "--workers", "0",
                 "--cls-loss", "focal", "--no-progress", "--out", str(out)])
    assert code == 0
    _, meta = load_weights(out / "detector.pt", expected_kind="detector")
    assert meta["metrics"]["metric"] == "AP@0.5" and meta["steps"] == 2


@pytest.mark.parametrize("args, message", [
    (["landmarks", "--data", "nosuchkind:1"], "cannot parse dataset spec"),
    (["landmarks", "--data", "synth-crops:0"], "holds no samples"),
    (["landmarks", "--data", "rhd:/nonexistent/RHD"], "not found"),
    (["landmarks"], "no training data"),
    (["landmarks", "--data", "synth-crops:9", "--lr", "-1"], "--lr must be > 0"),
    (["landmarks", "--data", "synth-crops:9", "--val-size", "20"], "lower --val-size"),
    (["landmarks", "--data", "synth-crops:30", "--val-size", "4", "--batch-size", "64"],
     "larger than the epoch"),
    (["landmarks", "--data", "synth-crops:30", "--val-size", "4", "--arch",
      '{"no_such_arg": 1}'], "does not fit"),
    (["detector", "--data", "synth-frames:9", "--resume"], "no checkpoint"),
])
def test_bad_input_is_a_clear_error_with_exit_code_2(tmp_path, capsys, args, message):
    assert main([*args, "--out", str(tmp_path / "x"), "--workers", "0"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err and "Traceback" not in err


def test_out_under_a_file_is_a_clear_error(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("mine")
    assert main(["landmarks", "--data", "synth-crops:9", "--out", str(tmp_path / "notes.txt" / "run")]) == 2
    err = capsys.readouterr().err
    assert "notes.txt is a file, not a folder" in err and "Traceback" not in err
    assert (tmp_path / "notes.txt").read_text() == "mine"


def test_an_existing_run_is_not_overwritten_without_being_asked(tmp_path, capsys):
    out = tmp_path / "run"
    out.mkdir()
    (out / "checkpoint.pt").write_bytes(b"an earlier run")
    args = ["landmarks", "--data", "synth-crops:24", "--val-size", "4", "--epoch-size", "8", "--batch-size", "4",
            "--epochs", "1", "--arch", json.dumps(TINY_LANDMARKS), "--workers", "0", "--no-progress", "--out", str(out)]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "already holds a run" in err and "--resume" in err and "--overwrite" in err
    assert (out / "checkpoint.pt").read_bytes() == b"an earlier run"
    assert main(args + ["--overwrite"]) == 0
    assert (out / "checkpoint.pt").read_bytes() != b"an earlier run"


def test_argparse_errors_exit_2_without_traceback():
    result = run_cli(["landmarks", "--data", "synth-crops:9", "--epochs", "many"], timeout=60)
    assert result.returncode == 2 and "invalid int value" in result.stderr
    assert "Traceback" not in result.stderr
    result = run_cli(["landmarks", "--arch", "{bad json"], timeout=60)
    assert result.returncode == 2 and "not valid JSON" in result.stderr


def test_sigterm_to_the_process_group_stops_with_a_checkpoint_and_resume_finishes(tmp_path):
    """As a cluster's pre-emption or `timeout` does it: the DataLoader worker gets the
    signal too and must not take the main process down before it checkpoints."""
    out = tmp_path / "term"
    args = ["landmarks", "--data", "synth-crops:100", "--val-size", "4", "--epoch-size", "400",
            "--batch-size", "2", "--epochs", "1", "--arch", json.dumps(TINY_LANDMARKS),
            "--workers", "1", "--log-every", "1", "--checkpoint-every", "0", "--no-progress",
            "--out", str(out)]
    env = dict(os.environ, PYTHONPATH=str(REPO))
    process = subprocess.Popen([sys.executable, "-m", "training.train", *args], cwd=REPO, env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and process.poll() is None:
        log = out / "log.csv"
        if log.is_file() and len(log.read_text().splitlines()) >= 3:  # header + 2 steps
            break
        time.sleep(0.05)
    os.killpg(process.pid, signal.SIGTERM)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 128 + signal.SIGTERM, stderr
    assert "stopped by signal" in stderr and "--resume" in stderr
    stopped_at = torch.load(out / "checkpoint.pt", weights_only=False)["step"]
    assert 2 <= stopped_at < 200
    assert load_weights(out / "landmarks.pt", expected_kind="landmarks")[1]["steps"] == stopped_at
    result = run_cli([*args, "--resume", "--max-steps", str(stopped_at + 2), "--workers", "0"])
    assert result.returncode == 0, result.stderr
    assert torch.load(out / "checkpoint.pt", weights_only=False)["step"] == stopped_at + 2
    assert load_weights(out / "landmarks.pt", expected_kind="landmarks")[1]["steps"] == stopped_at + 2


def test_init_weights_starts_from_shipped_weights_and_takes_their_arch(tmp_path):
    first = tmp_path / "first"
    assert main(["landmarks", "--data", "synth-crops:12", "--val-size", "4", "--epoch-size", "4",
                 "--batch-size", "4", "--epochs", "1", "--arch", json.dumps(TINY_LANDMARKS),
                 "--workers", "0", "--no-progress", "--out", str(first)]) == 0
    second = tmp_path / "second"
    args = ["landmarks", "--data", "synth-crops:12", "--val-size", "4", "--epoch-size", "4",
            "--batch-size", "4", "--epochs", "1", "--lr", "1e-12", "--workers", "0",
            "--no-progress", "--init-weights", str(first / "landmarks.pt"), "--out", str(second)]
    assert main(args) == 0
    assert main([*args, "--resume", "--epochs", "2"]) == 0  # the arch comes from the init weights again
    start, _ = load_weights(first / "landmarks.pt")
    end, meta = load_weights(second / "landmarks.pt")
    assert end.arch == start.arch and meta["config"]["init_weights"] == str(first / "landmarks.pt")
    for (name, a), b in zip(start.named_parameters(), end.parameters()):
        torch.testing.assert_close(a, b, atol=1e-3, rtol=0, msg=name)


def test_init_weights_of_another_kind_is_a_clear_error(tmp_path, capsys):
    det = tmp_path / "det"
    assert main(["detector", "--data", "synth-frames:8", "--val-size", "4", "--batch-size", "4",
                 "--epochs", "1", "--arch", json.dumps(TINY_DETECTOR), "--workers", "0",
                 "--no-progress", "--out", str(det)]) == 0
    code = main(["landmarks", "--data", "synth-crops:8", "--init-weights", str(det / "detector.pt"),
                 "--out", str(tmp_path / "lm")])
    assert code == 2
    assert "--init-weights" in capsys.readouterr().err


def test_best_weights_follow_the_best_validation_across_a_resume(tmp_path, monkeypatch):
    scores = iter([0.5, 0.7, 0.6, 0.65])
    monkeypatch.setattr("training.loops.tasks.LandmarkTask.validate",
                        lambda self, loader: {"val_loss": 1.0, "val_metric": next(scores)})
    out = tmp_path / "run"
    args = ["landmarks", "--data", "synth-crops:24", "--val-size", "4", "--epoch-size", "8", "--batch-size", "4",
            "--arch", json.dumps(TINY_LANDMARKS), "--workers", "0", "--no-progress", "--out", str(out)]
    assert main([*args, "--epochs", "3"]) == 0
    assert main([*args, "--epochs", "4", "--resume"]) == 0
    _, best = load_weights(out / "landmarks-best.pt", expected_kind="landmarks")
    _, last = load_weights(out / "landmarks.pt", expected_kind="landmarks")
    assert best["steps"] == 4 and best["metrics"]["val_metric"] == 0.7
    assert last["steps"] == 8 and last["metrics"]["val_metric"] == 0.65


@pytest.mark.parametrize("metric, best, expected", [
    (0.5, None, True), (0.6, 0.5, True), (0.5, 0.5, False), (0.4, 0.5, False),
    (float("nan"), 0.5, False), (0.1, float("nan"), True), (float("nan"), None, True),
])
def test_a_nan_validation_never_displaces_a_number(metric, best, expected):
    assert is_better(metric, best) is expected
