"""BatchNorm folding for fine-tuning (--fold-bn): the folded network computes what the
original does, weights files written from it are ordinary networks, and a fold-bn run
trains, resumes and refuses to start without trained weights."""

from __future__ import annotations

import copy
import json

import pytest
import torch
from torch import nn

from models.checkpoint import load_weights
from models.registry import build_model
from test_train_support import TINY_DETECTOR, TINY_LANDMARKS
from training.batchnorm_folding import fold_batchnorm, standard_state_dict
from training.train import main


def with_random_statistics(model: nn.Module, seed: int = 0) -> nn.Module:
    """model (eval mode) with random BatchNorm statistics and affine parameters, so that
    folding has something to fold."""
    generator = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for module in model.modules():
            if isinstance(module, nn.BatchNorm2d):
                n = module.num_features
                module.running_mean.copy_(torch.randn(n, generator=generator) * 0.5)
                module.running_var.copy_(torch.rand(n, generator=generator) + 0.5)
                module.weight.copy_(torch.rand(n, generator=generator) + 0.5)
                module.bias.copy_(torch.randn(n, generator=generator) * 0.2)
    return model.eval()


def outputs(model: nn.Module, x: torch.Tensor) -> list[torch.Tensor]:
    with torch.no_grad():
        out = model.forward_all(x) if getattr(model, "hand_heads", None) is not None else model(x)
    return list(out) if isinstance(out, (tuple, list)) else [out]


@pytest.mark.parametrize("kind, arch", [("landmarks", {**TINY_LANDMARKS, "hand_heads": True}),
                                        ("detector", TINY_DETECTOR)])
def test_a_folded_network_and_its_standard_weights_compute_what_the_original_does(kind, arch):
    original = with_random_statistics(build_model(kind, **arch))
    folded = copy.deepcopy(original)
    pairs = fold_batchnorm(folded)
    norms = sum(isinstance(m, nn.BatchNorm2d) for m in original.modules())
    assert len(pairs) > 0 and sum(isinstance(m, nn.BatchNorm2d) for m in folded.modules()) == norms - len(pairs)
    if kind == "landmarks":
        assert any(isinstance(folded.get_submodule(p.conv), nn.ConvTranspose2d) for p in pairs)
    x = torch.randn(2, 3, 256, 256, generator=torch.Generator().manual_seed(1))
    standard = build_model(kind, **arch).eval()
    standard.load_state_dict(standard_state_dict(folded.state_dict(), pairs))
    for expected, got, unfolded in zip(outputs(original, x), outputs(folded.eval(), x), outputs(standard, x)):
        torch.testing.assert_close(got, expected, atol=2e-4, rtol=1e-4)
        torch.testing.assert_close(unfolded, expected, atol=2e-4, rtol=1e-4)


def test_a_folded_network_trains_in_train_mode_as_it_evaluates():
    folded = with_random_statistics(build_model("landmarks", **TINY_LANDMARKS))
    fold_batchnorm(folded)
    x = torch.randn(2, 3, 256, 256, generator=torch.Generator().manual_seed(2))
    evaluated = outputs(folded.eval(), x)
    trained = outputs(folded.train(), x)
    assert not any(isinstance(m, nn.BatchNorm2d) for m in folded.modules())
    for a, b in zip(evaluated, trained):
        torch.testing.assert_close(a, b)


def tiny_run(tmp_path, *extra: str) -> list[str]:
    return ["landmarks", "--data", "synth-crops:12", "--val-size", "4", "--epoch-size", "4",
            "--batch-size", "4", "--epochs", "1", "--workers", "0", "--no-progress", *extra]


def test_fold_bn_fine_tunes_trained_weights_into_ordinary_weights_files_and_resumes(tmp_path):
    first = tmp_path / "first"
    assert main(tiny_run(tmp_path, "--arch", json.dumps(TINY_LANDMARKS), "--out", str(first))) == 0
    second = tmp_path / "second"
    args = tiny_run(tmp_path, "--lr", "1e-12", "--fold-bn", "--init-weights", str(first / "landmarks.pt"),
                    "--out", str(second))
    assert main(args) == 0
    assert main([*args, "--resume", "--epochs", "2"]) == 0
    start, _ = load_weights(first / "landmarks.pt")
    for name in ("landmarks.pt", "landmarks-best.pt"):
        end, meta = load_weights(second / name)
        assert meta["config"]["fold_bn"] is True and meta["steps"] == (2 if name == "landmarks.pt" else 1)
        assert set(end.state_dict()) == set(start.state_dict())
        x = torch.randn(1, 3, 256, 256, generator=torch.Generator().manual_seed(3))
        torch.testing.assert_close(outputs(end.float().eval(), x)[0], outputs(start.float().eval(), x)[0],
                                   atol=2e-2, rtol=2e-2)  # fp16 files, a learning rate of 1e-12


def test_fold_bn_without_trained_weights_is_a_clear_error(tmp_path, capsys):
    code = main(tiny_run(tmp_path, "--arch", json.dumps(TINY_LANDMARKS), "--fold-bn", "--out", str(tmp_path / "r")))
    assert code == 2
    assert "--fold-bn" in capsys.readouterr().err
