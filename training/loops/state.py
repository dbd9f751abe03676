"""Training checkpoints: written atomically, read back with clear errors.

A checkpoint (``checkpoint.pt`` in the run folder) is a dict with: ``model``,
``optimizer``, ``scheduler`` state dicts; ``epoch`` (the epoch in progress),
``batch_in_epoch`` (steps of it already done), ``step`` (optimiser steps in total);
``rng`` (python, numpy and torch generator states); ``config`` (TrainConfig.to_dict());
``metrics`` (the last validation results).
"""

from __future__ import annotations

import random
from pathlib import Path

import numpy as np
import torch

from models.atomic_file import write_atomically
from models.checkpoint import TRAINING_STATE_NAME
from runtime.errors import InputError
from training.train_config import RESUME_MAY_CHANGE, TrainConfig

CHECKPOINT_NAME = TRAINING_STATE_NAME


class ResumeError(InputError, ValueError):
    """The checkpoint to resume from is missing, unreadable or from different settings."""


def save_atomic(obj, path: Path) -> None:
    """torch.save ``obj`` to ``path`` through a temporary file and os.replace
    (models.atomic_file), so a run killed while saving never leaves a truncated file behind."""
    write_atomically(path, lambda handle: torch.save(obj, handle))


def rng_state() -> dict:
    """States of the python, numpy and torch (CPU and CUDA) random generators."""
    state = {"python": random.getstate(), "numpy": np.random.get_state(),
             "torch": torch.get_rng_state()}
    if torch.cuda.is_available():
        state["cuda"] = torch.cuda.get_rng_state_all()
    return state


def restore_rng(state: dict) -> None:
    """Set the generators back to a state from rng_state()."""
    random.setstate(state["python"])
    np.random.set_state(state["numpy"])
    torch.set_rng_state(state["torch"])
    if "cuda" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["cuda"])


def load_checkpoint(path: Path) -> dict:
    """Read a checkpoint written by save_atomic; ResumeError if it is missing or broken."""
    path = Path(path)
    if not path.is_file():
        raise ResumeError(f"--resume: no checkpoint at {path}; start the run without --resume "
                          "or point --out at the folder of the run to continue")
    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as err:  # torch raises many types for a corrupt file
        raise ResumeError(f"--resume: cannot read {path} ({type(err).__name__}: {err}); "
                          "the file is not a training checkpoint or is damaged") from None
    needed = {"model", "optimizer", "scheduler", "epoch", "batch_in_epoch", "step", "rng", "config"}
    if not isinstance(state, dict) or not needed <= set(state):
        raise ResumeError(f"--resume: {path} is not a FastHand training checkpoint "
                          f"(it lacks {sorted(needed - set(state)) if isinstance(state, dict) else 'everything'})")
    return state


def check_same_settings(saved: dict, config: TrainConfig) -> None:
    """ResumeError listing the settings that differ from the checkpoint's (except those a
    resumed run may change: training.train_config.RESUME_MAY_CHANGE). A setting the checkpoint
    lacks (added to TrainConfig after it was written) counts as its default value."""
    current = config.to_dict()
    defaults = TrainConfig().to_dict()
    differences = [f"--{key.replace('_', '-')}: checkpoint {saved.get(key, defaults[key])!r}, now {value!r}"
                   for key, value in current.items()
                   if key not in RESUME_MAY_CHANGE and saved.get(key, defaults[key]) != value]
    if differences:
        raise ResumeError("--resume: the checkpoint was made with other settings; use the "
                          "original ones or start a new run (--out elsewhere):\n  "
                          + "\n  ".join(differences))
