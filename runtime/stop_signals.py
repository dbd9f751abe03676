"""Stopping cleanly on Ctrl-C or SIGTERM: the camera's frame loop and the training loop
check a StopSignals between frames or steps, then close their files or write a checkpoint."""

from __future__ import annotations

import signal
import threading

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopSignals:
    """While entered (main thread of the process), SIGINT / SIGTERM only set ``signum``;
    a second one gets the handler that was there before (for SIGINT normally a
    KeyboardInterrupt). The previous handlers come back on exit. enabled=False (or another
    thread) installs nothing."""

    def __init__(self, enabled: bool = True) -> None:
        self.enabled = enabled and threading.current_thread() is threading.main_thread()
        self.signum: int | None = None
        self._previous: dict = {}

    @property
    def stopped(self) -> bool:
        """True once a stop signal came."""
        return self.signum is not None

    def __enter__(self) -> StopSignals:
        if self.enabled:
            for sig in STOP_SIGNALS:
                self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous = {}

    def _handle(self, signum, frame) -> None:
        self.signum = signum
        signal.signal(signum, self._previous[signum])
