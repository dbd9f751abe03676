"""`pip install .` gives a working runtime on its own: the wheel, installed into a fresh venv
without torch (and without the checkout on sys.path), runs the camera CLI on the demo clip.

The venv gets numpy, onnxruntime and opencv-python-headless from the package index, at the
versions this environment has; the test skips, saying so, when the index cannot be reached.
"""

import importlib.metadata
import importlib.util
import json
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
DEPENDENCIES = ("numpy", "onnxruntime", "opencv-python-headless")
FRAMES = 20


def pinned(name: str) -> str:
    """name==the version installed here, or name alone when it is not installed."""
    try:
        return f"{name}=={importlib.metadata.version(name)}"
    except importlib.metadata.PackageNotFoundError:
        return name


def run(command: list, cwd: Path, timeout: int) -> subprocess.CompletedProcess:
    return subprocess.run([str(c) for c in command], cwd=cwd, capture_output=True, text=True, timeout=timeout)


def build_wheel(work: Path) -> Path:
    """The wheel of a copy of the project files the build reads (the checkout stays untouched)."""
    source = work / "source"
    source.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(REPO / name, source / name)
    shutil.copytree(REPO / "runtime", source / "runtime", ignore=shutil.ignore_patterns("__pycache__"))
    isolation = ["--no-build-isolation"] if importlib.util.find_spec("setuptools") else []
    done = run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", *isolation, "-w", work / "dist",
                source], work, 300)
    assert done.returncode == 0, done.stderr[-2000:]
    return next((work / "dist").glob("fasthand-*.whl"))


@pytest.mark.slow
def test_wheel_in_a_fresh_venv_without_torch_runs_the_demo(exported_models, tmp_path):
    wheel = build_wheel(tmp_path)
    with zipfile.ZipFile(wheel) as archive:
        files = set(archive.namelist())
    assert {Path(f).parts[0] for f in files if ".dist-info/" not in f} == {"runtime"}
    assert {"runtime/demo/demo.mp4", "runtime/demo/labels.npz"} <= files

    venv = tmp_path / "venv"
    done = run([sys.executable, "-m", "venv", venv], tmp_path, 120)
    assert done.returncode == 0, done.stderr[-2000:]
    python = venv / "bin" / "python"
    pip = [python, "-m", "pip", "install", "--quiet", "--disable-pip-version-check"]
    done = run([*pip, *(pinned(name) for name in DEPENDENCIES)], tmp_path, 600)
    if done.returncode != 0:
        pytest.skip(f"cannot install the runtime's dependencies from the package index: {done.stderr.strip()[-300:]}")
    done = run([*pip, "--no-deps", "--no-index", wheel], tmp_path, 120)
    assert done.returncode == 0, done.stderr[-2000:]

    out = tmp_path / "demo.jsonl"
    done = run([python, "-m", "runtime.camera", "--source", "demo", "--headless", "--json", out,
                "--max-frames", FRAMES, "--exports", exported_models], tmp_path, 300)
    assert done.returncode == 0, done.stderr[-2000:]
    records = [json.loads(line) for line in out.read_text().splitlines()]
    assert [r["frame"] for r in records] == list(range(FRAMES))

    where = run([python, "-c", "import runtime; print(runtime.__file__)"], tmp_path, 60)
    assert Path(where.stdout.strip()).is_relative_to(venv)
    no_torch = run([python, "-c", "import torch"], tmp_path, 60)
    assert no_torch.returncode != 0 and "No module named 'torch'" in no_torch.stderr
