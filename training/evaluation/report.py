"""Writing reports: strict JSON files and the PCK curve figure."""

from __future__ import annotations

import json
import math
from pathlib import Path

from runtime.errors import InputError

REPORT_NAME = "report.json"
CURVE_NAME = "pck_curve.png"


def json_safe(value):
    """The value with NaN/inf floats replaced by None, so a report is strict JSON."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value


def write_json(path: Path, report: dict, name: str) -> None:
    """Write report (JSON-safe) as indented JSON to path, creating its folder; InputError
    "cannot write NAME: reason" when the file cannot be written."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(report, indent=2) + "\n")
    except OSError as exc:
        raise InputError(f"cannot write {name}: {exc.strerror or exc}") from None


def plot_pck_curve(curve: dict, title: str, path: Path) -> None:
    """PNG at path of PCK against the pixel threshold; curve: {"thresholds": [px], "pck": [fraction]}."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 4))
    ax.plot(curve["thresholds"], curve["pck"], "o-", lw=1.5, ms=3)
    ax.set_xlabel("threshold (px)")
    ax.set_ylabel("PCK")
    ax.set_ylim(0, 1)
    ax.set_xlim(0, max(curve["thresholds"]))
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
