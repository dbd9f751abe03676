"""The campaign's last word on a newly shipped pair: the calibrated pipeline's F1 on the
selection set, against that of the pair it replaces, calibrated the same way.

A network can win its own selection figure (landmark PCK on teacher boxes, detector AP)
and still make the whole pipeline worse: on 2026-12-24 a landmark trunk 0.011 better on
teacher boxes lowered the calibrated pipeline's selection F1 from 0.9455 to 0.943, and the
files had to be taken back by hand. The campaign therefore calibrates both pairs with
``python -m training.calibrate`` on the selection set and keeps the new pair only when its
F1 is higher by more than ``min_pipeline_gain`` (0.002 by default: on 2026-12-25 a detector
0.004 AP better passed with 0.0005, two more hands of 1030, and lost hands on every report
set: real_val 9 -> 8 of 12, the distilled test 61 -> 58 of 67, the held-out video's stills
130 -> 122 of 140); otherwise the replaced files go back in
place (they wait in RUN_DIR/replaced until then) and the new ones to RUN_DIR/not_kept.
The file of a network that did not ship gets the new pair's thresholds from calibration
too, so a copy of it waits there as well and goes back with them (``copy_aside``).

F1 is that of the pipeline section (both thresholds chosen together, files with hand
heads), else of the detector's score threshold alone.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

REPLACED = "replaced"
NOT_KEPT = "not_kept"


def calibrate_command(python: str, exports: Path, specs: list[str], json_path: Path,
                      write_weights: list[Path] = ()) -> list[str]:
    """The ``python -m training.calibrate`` command for an exported pair on the dataset specs,
    writing its report to json_path and, when write_weights (detector, landmarks) are given,
    the thresholds into those files."""
    command = [python, "-m", "training.calibrate", "--exports", str(exports), "--json", str(json_path)]
    if write_weights:
        command += ["--write-weights", *map(str, write_weights)]
    for spec in specs:
        command += ["--data", spec]
    return command


def calibrated_f1(report_path: Path) -> float | None:
    """The F1 a training.calibrate JSON report chose (module docstring); None when the file is
    missing or the calibration found no threshold."""
    if not report_path.is_file():
        return None
    report = json.loads(report_path.read_text())
    for section in ("pipeline", "score_threshold"):
        chosen = (report.get(section) or {}).get("chosen")
        if chosen and chosen.get("f1") is not None:
            return float(chosen["f1"])
    return None


def keeps_new_pair(new_f1: float | None, old_f1: float | None, min_gain: float) -> bool:
    """Whether the new pair stays: its F1 beats the old one's by more than min_gain; a pair
    that could not be calibrated loses to one that could, and when neither could the
    networks' own selection figures (which shipped them) decide."""
    if new_f1 is None or old_f1 is None:
        return old_f1 is None
    return new_f1 > old_f1 + min_gain


def set_aside(path: Path, folder: Path) -> Path:
    """Move a weights file into folder (created); returns its new path."""
    folder.mkdir(parents=True, exist_ok=True)
    return path.replace(folder / path.name)


def copy_aside(path: Path, folder: Path) -> Path:
    """Copy a weights file into folder (created), as it is before calibration writes its
    thresholds: the copy goes back when the pair is not kept. Returns the copy's path."""
    folder.mkdir(parents=True, exist_ok=True)
    return Path(shutil.copy2(path, folder / f"unshipped-{path.name}"))


def put_back(replaced: dict[str, Path], new: dict[str, Path], original: dict[str, Path], not_kept: Path) -> None:
    """Undo the shipping of the kinds in replaced: each new file moves into not_kept, each
    replaced file (set aside) back to its original path."""
    for kind, path in replaced.items():
        set_aside(new[kind], not_kept)
        path.replace(original[kind])
