"""The runtime imports and runs with torch and the training, export, models and tools packages made
unimportable (it must run on devices without PyTorch, installed without the rest of the repository)."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent

SCRIPT = textwrap.dedent("""
    import importlib.abc, sys

    BLOCKED = ("torch", "training", "export", "models", "tools")

    class Blocked(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in BLOCKED:
                raise ImportError(f"{name.split('.')[0]} is blocked in this test (import of {name!r})")
            return None

    sys.meta_path.insert(0, Blocked())
    for name in BLOCKED:
        sys.modules.pop(name, None)

    import pkgutil, importlib
    import runtime
    for module in pkgutil.iter_modules(runtime.__path__):
        importlib.import_module(f"runtime.{module.name}")

    import numpy as np
    from runtime.pipeline import HandPipeline
    pipeline = HandPipeline(sys.argv[1], detection_threshold=0.0)
    result = pipeline.process(np.random.default_rng(0).integers(0, 255, (480, 640, 3), dtype=np.uint8))
    assert result.hands, "threshold 0 must give hands"

    from runtime import camera
    assert camera.main(["--source", "demo", "--exports", sys.argv[1], "--headless", "--max-frames", "2",
                        "--json", sys.argv[2]]) == 0
    assert not [name for name in sys.modules if name.split(".")[0] in BLOCKED], "a blocked package was imported"
    print("ok without torch")
""")


def test_runtime_runs_without_torch(exported_models, tmp_path):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    result = subprocess.run([sys.executable, "-c", SCRIPT, str(exported_models), str(tmp_path / "o.jsonl")], cwd=REPO, env=env, capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 0, result.stderr[-3000:]
    assert "ok without torch" in result.stdout
    assert len((tmp_path / "o.jsonl").read_text().splitlines()) == 2
