"""One clock for the stages of a frame (runtime/results.py STAGES), shared by every pipeline."""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager

from runtime.results import STAGES


class StageTimer:
    """Milliseconds per stage of one frame: ``with timer.stage("crop"): ...`` adds the time
    spent inside to time_ms["crop"]. time_ms starts with every stage of STAGES at 0;
    ``finish()`` sets "total" to the time since the timer was made and returns time_ms."""

    def __init__(self) -> None:
        self.start = time.perf_counter()
        self.time_ms: dict[str, float] = dict.fromkeys(STAGES, 0.0)

    @contextmanager
    def stage(self, name: str) -> Iterator[None]:
        """Time the block into time_ms[name] (added to what the stage already took)."""
        begin = time.perf_counter()
        try:
            yield
        finally:
            self.time_ms[name] += (time.perf_counter() - begin) * 1e3

    def finish(self) -> dict[str, float]:
        """time_ms with "total", the whole frame, set."""
        self.time_ms["total"] = (time.perf_counter() - self.start) * 1e3
        return self.time_ms
