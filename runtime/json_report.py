"""Writing JSON reports: strict JSON (no NaN or infinity), and a clear error when the file cannot be written."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

from runtime.errors import OutputError


def json_safe(value):
    """The value with NaN/inf floats replaced by None, so a report is strict JSON."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value


def write_json(path: str | os.PathLike, report, name: str, indent: int = 2) -> None:
    """Write report (a dict or list; NaN/inf become null) as indented JSON to path, creating
    its folder. OutputError "cannot write NAME: reason; choose another path" when the file
    cannot be written (no permission, a file where a folder should be, a full disk)."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(json_safe(report), indent=indent, allow_nan=False) + "\n")
    except OSError as exc:
        raise OutputError(f"cannot write {name}: {exc.strerror or exc}; choose another path") from None
