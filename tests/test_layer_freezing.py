"""Fine-tuning with the high-resolution front frozen (--freeze-early): frozen layers get no
gradients and keep their weights and BatchNorm statistics while the rest trains, a run
writes them unchanged, and the option refuses to start without trained weights."""

from __future__ import annotations

import json

import pytest
import torch
from torch import nn

from models.checkpoint import load_weights
from models.registry import build_model
from test_train_support import TINY_DETECTOR, TINY_LANDMARKS
from training.layer_freezing import freeze_early_layers
from training.train import main


def early_names(model: nn.Module) -> set[str]:
    """state_dict names (parameters and buffers) of model.early_layers()."""
    prefixes = {name for name, module in model.named_modules()
                if any(module is layer for layer in model.early_layers())}
    return {key for key in model.state_dict() if any(key.startswith(p + ".") for p in prefixes)}


@pytest.mark.parametrize("kind, arch", [("landmarks", {**TINY_LANDMARKS, "hand_heads": True}),
                                        ("detector", TINY_DETECTOR)])
def test_frozen_front_keeps_weights_and_statistics_while_the_rest_trains(kind, arch):
    torch.manual_seed(0)
    model = build_model(kind, **arch)
    frozen = freeze_early_layers(model)
    front = early_names(model)
    assert frozen == sum(p.numel() for p in model.parameters() if not p.requires_grad) > 0
    assert any(".running_mean" in key for key in front)
    before = {k: v.clone() for k, v in model.state_dict().items()}
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-2)
    model.train()
    for _ in range(2):
        out = model(torch.randn(2, 3, 256, 256))
        loss = sum(o.float().square().mean() for o in (out if isinstance(out, tuple) else [out]))
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    assert all(p.grad is None for p in model.parameters() if not p.requires_grad)
    after = model.state_dict()
    changed = {k for k in after if after[k].is_floating_point() and not torch.equal(after[k], before[k])}
    assert not changed & front
    assert any(k.endswith(".weight") for k in changed - front)
    assert any(k.endswith(".running_mean") for k in changed - front)
    assert all(not m.training for layer in model.early_layers() for m in layer.modules())


def tiny_run(*extra: str) -> list[str]:
    return ["landmarks", "--data", "synth-crops:12", "--val-size", "4", "--epoch-size", "4",
            "--batch-size", "4", "--epochs", "1", "--workers", "0", "--no-progress", *extra]


def test_a_freeze_early_run_writes_its_front_unchanged_and_trains_the_rest(tmp_path):
    first = tmp_path / "first"
    assert main(tiny_run("--arch", json.dumps(TINY_LANDMARKS), "--out", str(first))) == 0
    second = tmp_path / "second"
    assert main(tiny_run("--lr", "1e-2", "--ema-decay", "0.9", "--freeze-early", "--init-weights", str(first / "landmarks.pt"),
                         "--out", str(second))) == 0
    start, _ = load_weights(first / "landmarks.pt")
    end, meta = load_weights(second / "landmarks.pt")
    assert meta["config"]["freeze_early"] is True
    front, a, b = early_names(start), start.state_dict(), end.state_dict()
    assert all(torch.equal(a[k], b[k]) for k in front)
    assert any(not torch.equal(a[k], b[k]) for k in set(a) - front if a[k].is_floating_point())


def test_freeze_early_without_trained_weights_is_a_clear_error(tmp_path, capsys):
    code = main(tiny_run("--arch", json.dumps(TINY_LANDMARKS), "--freeze-early", "--out", str(tmp_path / "r")))
    assert code == 2
    assert "--freeze-early" in capsys.readouterr().err
