"""benchmarks/soak.py: RSS samples over many frames, in both modes."""

import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def test_soak_samples_memory_in_both_modes(exported_models, tmp_path):
    done = subprocess.run([sys.executable, str(REPO / "benchmarks" / "soak.py"), "--exports", str(exported_models),
                           "--frames", "6", "--every", "3", "--json", str(tmp_path / "soak.json")],
                          cwd=REPO, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    report = json.loads((tmp_path / "soak.json").read_text())
    for mode in ("tracking", "detect-every-frame"):
        samples = report["modes"][mode]["samples"]
        assert [n for n, _ in samples] == [3, 6] and all(mb > 0 for _, mb in samples)
    assert "RSS" in done.stdout and "MiB over 6 frames" in done.stdout


def test_soak_refuses_samples_it_cannot_take(exported_models):
    done = subprocess.run([sys.executable, str(REPO / "benchmarks" / "soak.py"), "--exports", str(exported_models),
                           "--frames", "5", "--every", "10"], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and "no sample would be taken" in done.stderr
