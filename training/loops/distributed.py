"""Process-group set-up for torchrun (DistributedDataParallel) and plain single runs.

Under ``torchrun`` the environment gives RANK, WORLD_SIZE and LOCAL_RANK; each process
drives one GPU (cuda:LOCAL_RANK, NCCL backend) or, without GPUs, CPU cores (gloo).
Without torchrun the run is a single process.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import torch
import torch.distributed as dist

from training.train_config import ConfigError


@dataclass(frozen=True)
class DistEnv:
    """Where this process stands: rank among world_size, local_rank on its machine, device."""

    rank: int
    world_size: int
    local_rank: int
    local_world_size: int
    device: torch.device

    @property
    def is_main(self) -> bool:
        """True on the process that logs and writes files (rank 0)."""
        return self.rank == 0

    @property
    def distributed(self) -> bool:
        return self.world_size > 1


def choose_device(preference: str, local_rank: int) -> torch.device:
    """'auto' -> cuda:local_rank when CUDA is available, else cpu; 'cpu' / 'cuda' as asked.

    Raises RuntimeError when 'cuda' is asked for and none is available.
    """
    if preference == "cuda" and not torch.cuda.is_available():
        raise ConfigError("--device cuda was asked for but no CUDA GPU is available to torch; "
                           "use --device cpu or auto")
    if preference in ("cuda", "auto") and torch.cuda.is_available():
        return torch.device("cuda", local_rank % torch.cuda.device_count())
    return torch.device("cpu")


def setup_distributed(preference: str) -> DistEnv:
    """Join the torchrun process group when launched by torchrun; returns this process's DistEnv."""
    world_size = int(os.environ.get("WORLD_SIZE", "1"))
    rank = int(os.environ.get("RANK", "0"))
    local_rank = int(os.environ.get("LOCAL_RANK", "0"))
    local_world = int(os.environ.get("LOCAL_WORLD_SIZE", str(world_size)))
    device = choose_device(preference, local_rank)
    if world_size > 1 and not dist.is_initialized():
        if device.type == "cuda":
            torch.cuda.set_device(device)
        dist.init_process_group("nccl" if device.type == "cuda" else "gloo")
    return DistEnv(rank, world_size, local_rank, local_world, device)


def barrier(env: DistEnv) -> None:
    """Wait for every process (no-op in a single process)."""
    if env.distributed:
        dist.barrier()


def cleanup(env: DistEnv) -> None:
    """Leave the process group (no-op in a single process)."""
    if env.distributed and dist.is_initialized():
        dist.destroy_process_group()


def mean_over_processes(value: torch.Tensor, env: DistEnv) -> torch.Tensor:
    """All-reduce mean of a scalar tensor (returned unchanged in a single process)."""
    if not env.distributed:
        return value
    value = value.detach().clone()
    dist.all_reduce(value)
    return value / env.world_size


def load_on_rank0(load, env: DistEnv):
    """Run ``load()`` on rank 0 only and give its result to every process.

    Lets a multi-machine run resume from a checkpoint that only rank 0's machine holds.
    An exception raised by ``load`` on rank 0 is raised again on every process (same
    type when it takes a single message argument).
    """
    if not env.distributed:
        return load()
    payload = [None]
    if env.is_main:
        try:
            payload[0] = ("ok", load())
        except Exception as err:  # re-raised below on every rank
            payload[0] = ("error", (type(err), str(err)))
    dist.broadcast_object_list(payload, src=0)
    status, value = payload[0]
    if status == "error":
        kind, message = value
        raise kind(message)
    return value
