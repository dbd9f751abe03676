"""Running the campaign's commands: training jobs against a deadline, and one-off steps."""

from __future__ import annotations

import csv
import json
import signal
import statistics
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

from runtime.errors import WorkFailed

STOP_GRACE_S = 600
"""After SIGTERM a trainer finishes its step, validates and writes its checkpoint; this long at most."""
POLL_S = 5.0


class StepFailed(WorkFailed, RuntimeError):
    """A campaign step exited non-zero; the message names it and its log."""


@dataclass
class TrainingJob:
    """One network's training process: its command and the log file its output goes to."""

    kind: str
    command: list[str]
    log: Path
    process: subprocess.Popen | None = None

    def start(self) -> None:
        self.log.parent.mkdir(parents=True, exist_ok=True)
        with open(self.log, "a") as log:
            log.write("$ " + " ".join(self.command) + "\n")
            log.flush()
            self.process = subprocess.Popen(self.command, stdout=log, stderr=subprocess.STDOUT)


def run_until(jobs: list[TrainingJob], deadline: float, say=print) -> dict[str, int]:
    """Start every job, wait until all exit or ``deadline`` (time.time()) passes, then send
    SIGTERM to those still running and wait up to STOP_GRACE_S for them to write their
    checkpoints. Returns kind -> exit code (a job stopped by the clock exits 0)."""
    for job in jobs:
        job.start()
        say(f"[campaign] {job.kind}: started (pid {job.process.pid}), log {job.log}")
    while time.time() < deadline and any(job.process.poll() is None for job in jobs):
        time.sleep(min(POLL_S, max(0.0, deadline - time.time())))
    for job in jobs:
        if job.process.poll() is None:
            say(f"[campaign] {job.kind}: time is up, stopping it (it writes its checkpoint first)")
            job.process.send_signal(signal.SIGTERM)
    codes = {}
    for job in jobs:
        try:
            codes[job.kind] = job.process.wait(timeout=STOP_GRACE_S)
        except subprocess.TimeoutExpired:
            job.process.kill()
            codes[job.kind] = job.process.wait()
            say(f"[campaign] {job.kind}: did not stop within {STOP_GRACE_S} s and was killed")
    return codes


def run_step(name: str, command: list[str], log: Path, say=print) -> None:
    """Run one campaign step to completion with its output appended to ``log``; StepFailed if it fails."""
    say(f"[campaign] {name}: " + " ".join(command))
    log.parent.mkdir(parents=True, exist_ok=True)
    with open(log, "a") as out:
        out.write(f"$ {' '.join(command)}\n")
        out.flush()
        code = subprocess.call(command, stdout=out, stderr=subprocess.STDOUT)
    if code != 0:
        raise StepFailed(f"{name} failed (exit code {code}); its output is in {log}")


def training_figures(run: Path) -> dict:
    """Steps, median training images/s and the best validation of a run folder (its log.csv
    and checkpoint-free files only); empty values when the run wrote nothing."""
    rows = []
    log = run / "log.csv"
    if log.is_file():
        with open(log, newline="") as f:
            rows = list(csv.DictReader(f))
    speeds = [float(r["images_per_s"]) for r in rows if r.get("images_per_s")]
    scored = [(float(r["val_metric"]), int(r["step"])) for r in rows if r.get("val_metric")]
    config = json.loads((run / "config.json").read_text()) if (run / "config.json").is_file() else {}
    best = max(scored) if scored else None
    return {"steps": int(rows[-1]["step"]) if rows else 0,
            "images_per_s": statistics.median(speeds) if speeds else None,
            "minutes": float(rows[-1]["elapsed_s"]) / 60.0 if rows and rows[-1].get("elapsed_s") else None,
            "best_val_metric": best[0] if best else None, "best_step": best[1] if best else None,
            "batch_size": config.get("batch_size")}
