"""``python -m training.ship``: a run's weights become a shipped file with every stage."""

import pytest

from models.checkpoint import load_weights, save_weights
from models.registry import build_model
from test_train_support import TINY_LANDMARKS
from training.ship import ShipError, main, ship


def run_weights(path, steps, data, init="", metric=0.5):
    meta = {"data": data, "steps": steps, "command": f"python -m training.train landmarks --out {path.parent}",
            "metrics": {"metric": "PCK@0.2", "val_metric": metric},
            "config": {"task": "landmarks", "batch_size": 4, "init_weights": init}}
    return save_weights(path, build_model("landmarks", **TINY_LANDMARKS), "landmarks", meta)


def test_chain_of_runs_becomes_one_history_with_summed_steps(tmp_path):
    first = run_weights(tmp_path / "a" / "landmarks.pt", 10, ["synth-crops:100:1"])
    second = run_weights(tmp_path / "b" / "landmarks-best.pt", 5, ["synth-crops:100:1", "labels:real"],
                         init=str(first), metric=0.75)
    meta = ship(second, tmp_path / "shipped.pt", "2-core CPU", "card.md")
    assert meta["steps"] == 15 and meta["data"] == ["synth-crops:100:1", "labels:real"]
    assert len(meta["stages"]) == 2
    assert meta["stages"][0].endswith("# 10 steps, PCK@0.2 0.5000")
    assert meta["stages"][1].endswith("# 5 steps, PCK@0.2 0.7500")
    model, stored = load_weights(tmp_path / "shipped.pt", expected_kind="landmarks")
    assert stored == meta and all(model.arch[k] == v for k, v in TINY_LANDMARKS.items())


def test_a_shipped_init_file_contributes_its_recorded_stages(tmp_path):
    shipped = run_weights(tmp_path / "a" / "landmarks.pt", 10, ["synth-crops:100:1"])
    ship(shipped, tmp_path / "v1.pt", "2-core CPU", "card.md")
    third = run_weights(tmp_path / "c" / "landmarks.pt", 7, ["labels:real"], init=str(tmp_path / "v1.pt"))
    meta = ship(third, tmp_path / "v2.pt", "NVIDIA H100", "card.md")
    assert meta["steps"] == 17 and len(meta["stages"]) == 2 and meta["trained_on"] == "NVIDIA H100"
    with pytest.raises(ShipError, match="already a shipped file"):
        ship(tmp_path / "v2.pt", tmp_path / "v3.pt", "CPU", "card.md")


def test_missing_init_file_is_a_clear_error_and_cli_refuses_to_overwrite(tmp_path, capsys):
    lone = run_weights(tmp_path / "d" / "landmarks.pt", 3, ["x"], init=str(tmp_path / "gone.pt"))
    with pytest.raises(ShipError, match="--init-weights file, which cannot be read"):
        ship(lone, tmp_path / "out.pt", "CPU", "card.md")
    first = run_weights(tmp_path / "e" / "landmarks.pt", 3, ["x"])
    ship(first, tmp_path / "out.pt", "CPU", "card.md")
    assert main([str(first), "--out", str(tmp_path / "out.pt"), "--trained-on", "CPU"]) == 2
    assert "--overwrite" in capsys.readouterr().err
    assert main([str(tmp_path / "nothing.pt"), "--out", str(tmp_path / "new.pt"), "--trained-on", "CPU"]) == 2
    assert "does not exist" in capsys.readouterr().err
