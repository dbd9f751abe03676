"""benchmarks/train_speed.py: training images per second in float32, bfloat16, with folded
BatchNorm and folded with the front frozen, bad input."""

import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def train_speed(*args):
    return subprocess.run([sys.executable, str(REPO / "benchmarks" / "train_speed.py"), *map(str, args)],
                          cwd=REPO, capture_output=True, text=True, timeout=300)


def test_reports_every_setting_and_its_ratio_to_float32(tmp_path):
    out = tmp_path / "speed.json"
    result = train_speed("--kinds", "detector", "--steps", "1", "--json", out)
    assert result.returncode == 0, result.stderr
    figures = json.loads(out.read_text())["detector"]
    assert figures["fp32_images_per_s"] > 0 and figures["bf16_images_per_s"] > 0
    for name in ("bf16", "fold_bn", "fold_bn_freeze"):
        assert figures[f"{name}_images_per_s"] > 0 and figures[f"{name}_over_fp32"] > 0
    assert "img/s" in result.stdout


def test_unknown_network_exits_2():
    result = train_speed("--kinds", "landmarks,classifier")
    assert result.returncode == 2 and "unknown ['classifier']" in result.stderr
