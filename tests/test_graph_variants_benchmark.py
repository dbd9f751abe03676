"""benchmarks/graph_variants.py: equivalent forms checked against the shipped file and timed; a
shipped file from other weights is refused."""

import json
import subprocess
import sys
from pathlib import Path

import torch

from export.exporter import ExportSettings, export_all
from models.checkpoint import save_weights
from models.registry import build_model

REPO = Path(__file__).resolve().parent.parent


def graph_variants(*args):
    return subprocess.run([sys.executable, str(REPO / "benchmarks" / "graph_variants.py"), *map(str, args)],
                          cwd=REPO, capture_output=True, text=True, timeout=600)


def test_times_the_raw_input_form_of_the_detector(tmp_path):
    torch.manual_seed(3)
    weights = tmp_path / "weights"
    weights.mkdir()
    save_weights(weights / "detector-test.pt", build_model("detector"), "detector", {})
    exports = tmp_path / "exports"
    export_all(ExportSettings(out=exports, weights_dir=weights, parity_count=1), kinds=("detector",))
    out = tmp_path / "forms.json"
    result = graph_variants("--kinds", "detector", "--exports", exports, "--weights-dir", weights,
                            "--runs", 2, "--warmup", 0, "--json", out)
    assert result.returncode == 0, result.stderr
    rows = {row["form"]: row for row in json.loads(out.read_text())}
    assert set(rows) == {"shipped", "raw-input"}
    assert rows["shipped"]["ratio_to_shipped"] == 1.0 and rows["raw-input"]["median_ms"] > 0
    assert rows["raw-input"]["max_abs_difference"] <= 1e-4
    assert "raw-input" in result.stdout


def test_a_shipped_file_of_other_weights_is_refused(tmp_path, exported_models):
    torch.manual_seed(4)
    weights = tmp_path / "weights"
    weights.mkdir()
    save_weights(weights / "detector-other.pt", build_model("detector"), "detector", {})
    result = graph_variants("--kinds", "detector", "--exports", exported_models, "--weights-dir", weights, "--runs", 1)
    assert result.returncode != 0
    assert "differ from" in result.stderr and "make export" in result.stderr


def test_missing_weights_say_so(tmp_path, exported_models):
    result = graph_variants("--kinds", "detector", "--exports", exported_models, "--weights-dir", tmp_path)
    assert result.returncode != 0 and "no detector weights" in result.stderr
