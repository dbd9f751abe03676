"""Distributed training: torchrun with two CPU processes on the gloo backend."""

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import torch

from models.checkpoint import load_weights
from test_train_support import TINY_LANDMARKS

REPO = Path(__file__).resolve().parents[1]


def torchrun(out, *extra):
    env = dict(os.environ, PYTHONPATH=str(REPO), OMP_NUM_THREADS="1")
    command = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node", "2",
               "-m", "training.train", "landmarks", "--data", "synth-crops:20", "--val-size", "4",
               "--epoch-size", "8", "--batch-size", "4", "--device", "cpu",
               "--arch", json.dumps(TINY_LANDMARKS), "--workers", "0", "--log-every", "1",
               "--no-progress", "--out", str(out), *extra]
    return subprocess.run(command, cwd=REPO, env=env, capture_output=True, text=True, timeout=120)


def test_torchrun_two_cpu_processes_train_resume_and_only_rank_0_writes(tmp_path):
    out = tmp_path / "ddp"
    result = torchrun(out, "--epochs", "2")
    assert result.returncode == 0, result.stderr[-3000:]
    assert "2 process(es) on cpu" in result.stderr
    assert result.stderr.count("[train] landmarks:") == 1  # rank 0 alone reports
    rows = list(csv.DictReader((out / "log.csv").open()))
    # 8 items per epoch / (2 per process x 2 processes) = 2 steps per epoch.
    assert [r["step"] for r in rows if r["train_loss"]] == ["1", "2", "3", "4"]
    assert len([r for r in rows if r["val_metric"]]) == 2
    state = torch.load(out / "checkpoint.pt", weights_only=False)
    assert state["step"] == 4 and not any(k.startswith("module.") for k in state["model"])
    _, meta = load_weights(out / "landmarks.pt", expected_kind="landmarks")
    assert meta["steps"] == 4
    resumed = torchrun(out, "--epochs", "3", "--resume")
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    assert "resuming at step 4" in resumed.stderr
    assert torch.load(out / "checkpoint.pt", weights_only=False)["step"] == 6
