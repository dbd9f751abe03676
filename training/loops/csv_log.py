"""The run's CSV log: one row every few steps and one after each validation."""

from __future__ import annotations

import csv
from pathlib import Path

COLUMNS = ("step", "epoch", "lr", "train_loss", "val_loss", "val_metric", "images_per_s",
           "elapsed_s")
"""log.csv columns; val_* are empty on training rows and train_loss on validation rows."""


class CsvLog:
    """Appends rows to ``path``.

    On resume (resume_step given) the rows written after the checkpoint are dropped
    first: those of later steps and, when the checkpoint lies inside an epoch
    (mid_epoch), the validation row of the stop at that step, which the resumed run
    does not repeat.
    """

    def __init__(self, path: Path, resume_step: int | None = None, mid_epoch: bool = False) -> None:
        self.path = Path(path)
        rows = []
        if resume_step is not None and self.path.is_file():
            with self.path.open(newline="") as f:
                rows = [row for row in csv.DictReader(f)
                        if int(row["step"]) < resume_step or (int(row["step"]) == resume_step and not
                                                              (mid_epoch and row["val_loss"]))]
        with self.path.open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=COLUMNS)
            writer.writeheader()
            writer.writerows(rows)

    def write(self, **values) -> None:
        """Append one row; missing columns stay empty, floats get 6 significant digits."""
        row = {key: (f"{value:.6g}" if isinstance(value, float) else value)
               for key, value in values.items()}
        with self.path.open("a", newline="") as f:
            csv.DictWriter(f, fieldnames=COLUMNS).writerow(row)


def read_log(path: Path) -> list[dict]:
    """Rows of a log.csv as dicts of floats (None where a cell is empty)."""
    with Path(path).open(newline="") as f:
        return [{key: (float(value) if value not in ("", None) else None) for key, value in row.items()}
                for row in csv.DictReader(f)]
