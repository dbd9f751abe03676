"""benchmarks/model_speed.py on the exported files: figures, JSON report, bad input."""

import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def model_speed(*args):
    return subprocess.run([sys.executable, str(REPO / "benchmarks" / "model_speed.py"), *map(str, args)],
                          cwd=REPO, capture_output=True, text=True, timeout=120)


def test_reports_median_and_p90_of_both_models(exported_models, tmp_path):
    out = tmp_path / "speed.json"
    result = model_speed("--exports", exported_models, "--runs", "5", "--warmup", "1", "--threads", "1",
                         "--json", out)
    assert result.returncode == 0, result.stderr
    figures = json.loads(out.read_text())
    assert [f["model"] for f in figures] == ["fasthand_landmarks.onnx", "fasthand_detector.onnx"]
    for f in figures:
        assert f["provider"] == "CPUExecutionProvider" and f["threads"] == 1 and f["runs"] == 5
        assert 0 < f["min_ms"] <= f["median_ms"] <= f["p90_ms"]
    assert "median" in result.stdout and "p90" in result.stdout


def test_missing_models_exit_2(tmp_path):
    result = model_speed("--exports", tmp_path)
    assert result.returncode == 2 and "make export" in result.stderr and "Traceback" not in result.stderr
