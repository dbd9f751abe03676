"""benchmarks/detector_capacity.py: size, latency and training speed per detector width, bad input."""

import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def capacity(*args):
    return subprocess.run([sys.executable, str(REPO / "benchmarks" / "detector_capacity.py"), *map(str, args)],
                          cwd=REPO, capture_output=True, text=True, timeout=600)


def test_wider_detectors_are_bigger_and_every_figure_is_measured(tmp_path):
    out = tmp_path / "capacity.json"
    result = capacity("--widths", "0.25,0.5", "--runs", "3", "--train-steps", "1", "--json", out)
    assert result.returncode == 0, result.stderr
    rows = json.loads(out.read_text())["rows"]
    assert [r["width"] for r in rows] == [0.25, 0.5]
    assert rows[1]["parameters"] > rows[0]["parameters"] and rows[1]["macs"] > rows[0]["macs"]
    assert all(r["onnx_median_ms"] > 0 and r["train_images_per_s"] > 0 for r in rows)
    assert rows[0]["ms_over_first"] == 1.0 and "budget" in result.stdout


def test_bad_widths_exit_2():
    result = capacity("--widths", "wide")
    assert result.returncode == 2 and "comma-separated numbers" in result.stderr
