"""One clock for the stages of a frame (runtime/results.py STAGES), shared by every pipeline."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from runtime.results import STAGES

CLOCKS: dict[str, Callable[[], float]] = {"wall": time.perf_counter, "cpu": time.thread_time}
"""Stage clocks by name: "wall" (elapsed time, the default) or "cpu" (CPU time of the calling
thread, which other processes on a shared machine change less than wall time, though they
still share its caches; it counts only work done on that thread, so it measures a pipeline
whose sessions run one intra-op thread)."""


class StageTimer:
    """Milliseconds per stage of one frame: ``with timer.stage("crop"): ...`` adds the time
    spent inside to time_ms["crop"]. time_ms starts with every stage of STAGES at 0;
    ``finish()`` sets "total" to the time since the timer was made and returns time_ms.
    clock: seconds as a float, one of CLOCKS (default wall time)."""

    def __init__(self, clock: Callable[[], float] = time.perf_counter) -> None:
        self.clock = clock
        self.start = clock()
        self.time_ms: dict[str, float] = dict.fromkeys(STAGES, 0.0)

    @contextmanager
    def stage(self, name: str) -> Iterator[None]:
        """Time the block into time_ms[name] (added to what the stage already took)."""
        begin = self.clock()
        try:
            yield
        finally:
            self.time_ms[name] += (self.clock() - begin) * 1e3

    def finish(self) -> dict[str, float]:
        """time_ms with "total", the whole frame, set."""
        self.time_ms["total"] = (self.clock() - self.start) * 1e3
        return self.time_ms
