"""Evaluation report files: their names and the PCK curve figure (JSON goes through runtime/json_report.py)."""

from __future__ import annotations

from pathlib import Path

REPORT_NAME = "report.json"
CURVE_NAME = "pck_curve.png"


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
