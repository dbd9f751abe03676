"""Train the landmark network or the hand detector.

    python -m training.train landmarks --data synth-crops:1000000 --epoch-size 20000 --out runs/lm
    python -m training.train detector --data synth-frames:1000000 --epoch-size 8000 --out runs/det
    torchrun --nproc_per_node 8 -m training.train landmarks --data ... --out runs/lm8

The same command runs on this CPU, one GPU, or many GPUs and machines under torchrun
(DistributedDataParallel; rank 0 alone logs and writes files). The run folder receives
``log.csv``, ``curves.png``, ``checkpoint.pt`` (everything ``--resume`` needs),
``<task>-best.pt`` (the weights of the best validation so far) and at the end ``<task>.pt``,
the compact weights of the last step (models.checkpoint.save_weights; ship either with
``python -m training.ship``). With ``--ema-decay`` both hold the weights' moving average.
Every setting is explained in training/train_config.py and by ``--help``.
"""

from __future__ import annotations

import json
import math
import os
import signal
import sys
import time
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path

from runtime.errors import WorkFailed, interruptible_imports, run_cli

with interruptible_imports(__name__):
    import cv2
    import torch
    from torch.nn.parallel import DistributedDataParallel
    from torch.utils.data import DataLoader
    from tqdm import tqdm

    from models.checkpoint import CheckpointError, load_weights, save_weights
    from models.registry import build_model
    from runtime.output_paths import check_outputs
    from runtime.stop_signals import StopSignals
    from training.batchnorm_folding import fold_batchnorm, standard_state_dict
    from training.layer_freezing import freeze_early_layers
    from training.train_config import ConfigError, TrainConfig, parse_config
    from training.loops.csv_log import CsvLog
    from training.loops.distributed import DistEnv, barrier, cleanup, load_on_rank0, mean_over_processes, setup_distributed
    from training.loops.sampler import EpochSampler
    from training.loops.data_specs import split_sources
    from training.loops.state import CHECKPOINT_NAME, ResumeError, check_same_settings, load_checkpoint, restore_rng, rng_state, save_atomic
    from training.loops.tasks import make_task
    from training.loops.weight_average import WeightAverage
    from training.plots import plot_training_curves

MAX_AUTO_WORKERS = 8
NONFINITE_PATIENCE = 20
"""Steps in a row with non-finite gradients after which training stops (TrainingDiverged)."""


def usable_cores() -> int:
    """CPU cores this process may run on (its affinity mask, else os.cpu_count())."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # platforms without sched_getaffinity
        return os.cpu_count() or 1


def auto_workers(config: TrainConfig, env: DistEnv) -> int:
    """DataLoader workers per process: config.workers, or when -1 one per spare core
    (cores / processes - 1, at most MAX_AUTO_WORKERS)."""
    if config.workers >= 0:
        return config.workers
    cores = usable_cores() // env.local_world_size
    return max(0, min(MAX_AUTO_WORKERS, cores - 1))


def configure_threads(config: TrainConfig, env: DistEnv) -> int:
    """Set torch's intra-op threads (config.threads, or cores / processes); returns it."""
    threads = config.threads or max(1, usable_cores() // env.local_world_size)
    torch.set_num_threads(threads)
    return threads


def lr_factor(config: TrainConfig, steps_per_epoch: int):
    """Learning-rate multiplier per step: rising linearly to 1 over warmup_steps, 1 until
    lr_decay_after epochs, then lr_decay per epoch."""
    def factor(step: int) -> float:
        warmup = min(1.0, (step + 1) / config.warmup_steps) if config.warmup_steps else 1.0
        return warmup * config.lr_decay ** max(0.0, step / steps_per_epoch - config.lr_decay_after)
    return factor


class TrainingDiverged(WorkFailed):
    """The loss stayed non-finite (NaN / Inf) for NONFINITE_PATIENCE steps (exit code 1)."""


@dataclass
class TrainResult:
    """What a run ended with: last validation metrics, optimiser steps done, and the
    signal number that stopped it early (None when it ran to the end)."""

    metrics: dict
    steps: int
    stopped_by_signal: int | None = None


def init_worker(worker_id: int) -> None:
    """DataLoader worker set-up: one OpenCV thread (torch already uses one), so workers
    and training threads do not oversubscribe the cores; SIGINT / SIGTERM ignored, so a
    signal sent to the whole process group (Ctrl-C, timeout, a cluster's pre-emption)
    leaves the main process to stop cleanly and write its checkpoint."""
    cv2.setNumThreads(1)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)


def make_loader(dataset, sampler, batch_size: int, workers: int, collate, env: DistEnv,
                seed: int) -> DataLoader:
    """DataLoader over ``sampler``; its own generator keeps the global RNG untouched."""
    return DataLoader(dataset, batch_size=batch_size, sampler=sampler, drop_last=True,
                      num_workers=workers, collate_fn=collate, persistent_workers=workers > 0,
                      pin_memory=env.device.type == "cuda", worker_init_fn=init_worker,
                      generator=torch.Generator().manual_seed(seed))


def stop_workers(loader: DataLoader | None) -> None:
    """Stop a DataLoader's persistent workers now. They ignore SIGTERM (init_worker), so
    an interpreter exit that still had to terminate them would wait for ever."""
    iterator = getattr(loader, "_iterator", None)
    if iterator is not None:
        iterator._shutdown_workers()
        loader._iterator = None


def is_better(metric: float, best: float | None) -> bool:
    """Whether a validation metric (higher is better) beats the best so far (None: no best
    yet); a NaN metric never beats a number, and any number beats a NaN best."""
    if best is None or math.isnan(best):
        return best is None or not math.isnan(metric)
    return metric > best


class Trainer:
    """One training run: set up from a config, then ``fit()``.

    Attributes other code may read: ``task`` (LandmarkTask / DetectorTask, holding the
    plain ``model``), ``optimizer``, ``scheduler``, ``sampler``, ``step`` (optimiser
    steps done), ``epoch`` and ``batch_in_epoch`` (where the run stands), ``metrics``
    (the last validation results), ``best`` (step and metrics of the best validation so far,
    whose weights are in <out>/<task>-best.pt), ``average`` (the WeightAverage that is
    validated and written instead of the weights when config.ema_decay > 0, else None),
    ``folded`` (the BatchNorms folded into convolutions by --fold-bn; empty without it).
    """

    def __init__(self, config: TrainConfig, env: DistEnv, train_source=None, val_source=None,
                 command: str = "") -> None:
        self.config, self.env, self.command = config, env, command
        self.out = Path(config.out)
        check_run_folder(self.out, config)
        self.threads = configure_threads(config, env)
        self.workers = auto_workers(config, env)
        if config.batch_size % env.world_size:
            raise ConfigError(f"--batch-size {config.batch_size} must be a multiple of the "
                              f"{env.world_size} processes")
        per_process = config.batch_size // env.world_size
        init_model = initial_weights(config) if config.init_weights else None
        if init_model is not None:
            config.arch = init_model.arch
        checkpoint = None
        if config.resume:
            checkpoint = load_on_rank0(lambda: load_checkpoint(self.out / CHECKPOINT_NAME), env)
            check_same_settings(checkpoint["config"], config)
        self.train_source, self.val_source = split_sources(config, train_source, val_source)
        self.epoch_size = config.epoch_size or len(self.train_source)
        torch.manual_seed(config.seed)
        try:
            self.task = make_task(config, env.device)
        except TypeError as err:
            raise ConfigError(f"--arch {json.dumps(config.arch)} does not fit the {config.task} "
                              f"network: {err}") from None
        self.sampler = EpochSampler(self.epoch_size, per_process, config.seed, env.rank, env.world_size)
        if self.sampler.steps_per_epoch == 0:
            raise ConfigError(f"--batch-size {config.batch_size} is larger than the epoch "
                              f"({self.epoch_size} items): lower it or raise --epoch-size")
        self.loader = make_loader(self.task.train_dataset(self.train_source), self.sampler,
                                  per_process, self.workers, self.task.collate, env, config.seed)
        self.val_loader = None
        if self.val_source is not None and env.is_main:
            self.val_loader = DataLoader(self.task.val_dataset(self.val_source),
                                         batch_size=min(per_process, 64), shuffle=False,
                                         num_workers=self.workers, collate_fn=self.task.collate,
                                         persistent_workers=self.workers > 0,
                                         worker_init_fn=init_worker)
        if env.device.type == "cuda":
            torch.backends.cudnn.benchmark = True
        if init_model is not None and checkpoint is None:
            self.task.model.load_state_dict(init_model.state_dict())
        self.folded = fold_batchnorm(self.task.model) if config.fold_bn else []
        if config.freeze_early:
            freeze_early_layers(self.task.model)
        self.model = self.task.model.to(env.device)
        if config.channels_last:
            self.model.to(memory_format=torch.channels_last)
        self.optimizer = torch.optim.Adam(self.model.parameters(), lr=config.lr,
                                          weight_decay=config.weight_decay)
        self.scheduler = torch.optim.lr_scheduler.LambdaLR(
            self.optimizer, lr_factor(config, self.sampler.steps_per_epoch))
        self.epoch, self.batch_in_epoch, self.step, self.metrics, self.best = 0, 0, 0, {}, {}
        self.nonfinite_steps = 0
        self.average = WeightAverage(self.model, config.ema_decay) if config.ema_decay else None
        if checkpoint is not None:
            self.restore(checkpoint)
        if env.distributed:
            self.task.train_module = DistributedDataParallel(
                self.task.train_module,
                device_ids=[env.device.index] if env.device.type == "cuda" else None)
        self.log = None
        if env.is_main:
            self.out.mkdir(parents=True, exist_ok=True)
            self.log = CsvLog(self.out / "log.csv", resume_step=self.step if checkpoint else None,
                              mid_epoch=self.batch_in_epoch > 0)
            (self.out / "config.json").write_text(json.dumps(config.to_dict(), indent=2) + "\n")
        self.validated_at = None
        self.start = time.perf_counter()

    def restore(self, checkpoint: dict) -> None:
        """Load model, optimiser, scheduler, RNG and position from a checkpoint dict."""
        try:
            self.model.load_state_dict(checkpoint["model"])
            self.optimizer.load_state_dict(checkpoint["optimizer"])
        except (RuntimeError, ValueError) as err:
            raise ResumeError(f"--resume: {self.out / CHECKPOINT_NAME} does not fit this network "
                              f"({str(err).splitlines()[0]}); it was written by other code") from None
        self.scheduler.load_state_dict(checkpoint["scheduler"])
        restore_rng(checkpoint["rng"])
        self.epoch, self.batch_in_epoch = checkpoint["epoch"], checkpoint["batch_in_epoch"]
        self.step, self.metrics = checkpoint["step"], checkpoint.get("metrics", {})
        self.best = checkpoint.get("best", {})
        if self.average is not None and "weight_average" in checkpoint:
            self.average.load_state_dict(checkpoint["weight_average"])

    def evaluated_weights(self):
        """Context in which self.model holds the weights that are validated and written:
        the weight average when there is one, else the weights themselves."""
        return self.average.applied_to(self.model) if self.average is not None else nullcontext(self.model)

    def describe(self) -> str:
        """One line saying what this run trains on, with what."""
        c, env = self.config, self.env
        n_val = len(self.val_source) if self.val_source is not None else 0
        resumed = f"; resuming at step {self.step}" if c.resume else ""
        return (f"[train] {c.task}: {len(self.train_source)} training items ({self.epoch_size} per "
                f"epoch, {self.sampler.steps_per_epoch} steps of {c.batch_size}), {n_val} "
                f"validation items; {env.world_size} process(es) on {env.device}, {self.threads} "
                f"threads, {self.workers} workers{resumed}")

    def save(self) -> None:
        """Write checkpoint.pt (rank 0, atomically); every process waits for it."""
        if self.env.is_main:
            save_atomic({"model": self.model.state_dict(), "optimizer": self.optimizer.state_dict(),
                         "scheduler": self.scheduler.state_dict(), "epoch": self.epoch,
                         "batch_in_epoch": self.batch_in_epoch, "step": self.step,
                         "rng": rng_state(), "config": self.config.to_dict(),
                         "metrics": self.metrics, "best": self.best,
                         **({"weight_average": self.average.state_dict()} if self.average else {})},
                        self.out / CHECKPOINT_NAME)
        barrier(self.env)

    def validate(self) -> None:
        """Validation pass on rank 0 (others wait): updates metrics, logs a CSV row."""
        self.validated_at = self.step
        if self.env.is_main and self.val_loader is not None:
            with self.evaluated_weights():
                self.validate_on_rank0()
        barrier(self.env)

    def validate_on_rank0(self) -> None:
        """validate()'s work: metrics, CSV row, message and, when best, <task>-best.pt."""
        self.metrics = self.task.validate(self.val_loader)
        self.log.write(step=self.step, epoch=self.step / self.sampler.steps_per_epoch,
                       lr=self.scheduler.get_last_lr()[0], val_loss=self.metrics["val_loss"],
                       val_metric=self.metrics["val_metric"], elapsed_s=time.perf_counter() - self.start)
        extras = ", ".join(f"{k} {v:.4g}" for k, v in self.metrics.items())
        tqdm.write(f"[val] step {self.step}: {self.task.metric_name} "
                   f"{self.metrics['val_metric']:.4f} ({extras})", file=sys.stderr)
        if is_better(self.metrics["val_metric"], self.best.get("val_metric")):
            self.best = {"step": self.step, **self.metrics}
            save_weights(self.out / f"{self.config.task}-best.pt", self.weights_model(), self.config.task,
                         self.weights_meta())

    def weights_model(self) -> torch.nn.Module:
        """The network as weights files hold it: self.model, or with --fold-bn an unfolded
        copy of it (on the CPU) that computes the same."""
        if not self.folded:
            return self.model
        standard = build_model(self.config.task, **self.model.arch)
        standard.load_state_dict(standard_state_dict({k: v.cpu() for k, v in self.model.state_dict().items()},
                                                     self.folded))
        return standard

    def weights_meta(self) -> dict:
        """The meta of a weights file of the model as it is now (models/checkpoint.py)."""
        c = self.config
        return {"data": list(c.data), "val_data": list(c.val_data), "steps": self.step,
                "epochs": self.step / self.sampler.steps_per_epoch, "command": self.command,
                "metrics": {"metric": self.task.metric_name, **self.metrics},
                "config": c.to_dict(), "checkpoint": str(self.out / CHECKPOINT_NAME)}

    def train_step(self, batch) -> torch.Tensor:
        """One optimiser step on a batch; returns the detached loss. A step whose gradients are
        not finite (NaN / Inf: a NaN label, or a learning rate that diverges) leaves the weights
        as they were; NONFINITE_PATIENCE such steps in a row raise TrainingDiverged."""
        loss = self.task.loss(batch)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if self.config.grad_clip > 0:
            torch.nn.utils.clip_grad_norm_(self.model.parameters(), self.config.grad_clip)
        if gradients_are_finite(self.model):
            self.optimizer.step()
            if self.average is not None:
                self.average.update(self.model)
            self.nonfinite_steps = 0
        else:
            self.optimizer.zero_grad(set_to_none=True)
            self.nonfinite_steps += 1
            if self.nonfinite_steps >= NONFINITE_PATIENCE:
                raise TrainingDiverged(f"the loss was not finite for {self.nonfinite_steps} steps in a row (up to "
                                       f"step {self.step}); the weights were not changed by those steps. Check the "
                                       "labels for NaN / Inf values, or lower --lr")
        self.scheduler.step()
        self.step += 1
        self.batch_in_epoch += 1
        return loss.detach()

    def log_training(self, loss_sum: torch.Tensor, steps: int, seconds: float, bar) -> None:
        """CSV row and progress-bar text for the last ``steps`` steps (mean over processes)."""
        mean_loss = float(mean_over_processes(loss_sum, self.env)) / steps
        speed = steps * self.config.batch_size / seconds
        if not self.env.is_main:
            return
        if not math.isfinite(mean_loss):
            tqdm.write(f"[train] warning: loss is {mean_loss} at step {self.step} (those steps were skipped): "
                       "NaN / Inf labels, or lower --lr", file=sys.stderr)
        lr = self.scheduler.get_last_lr()[0]
        self.log.write(step=self.step, epoch=self.step / self.sampler.steps_per_epoch, lr=lr,
                       train_loss=mean_loss, images_per_s=speed,
                       elapsed_s=time.perf_counter() - self.start)
        bar.set_postfix(loss=f"{mean_loss:.3g}", lr=f"{lr:.2g}", img_s=f"{speed:.1f}")

    def reached_max_steps(self) -> bool:
        return bool(self.config.max_steps) and self.step >= self.config.max_steps

    def fit(self) -> TrainResult:
        """Train until config.epochs or config.max_steps (or SIGINT/SIGTERM), validating
        and checkpointing after every epoch; at the end (a stop signal included) write
        curves and weights."""
        env = self.env
        if env.is_main:
            print(self.describe(), file=sys.stderr)
        with StopSignals(enabled=not env.distributed) as stop:
            self.run_epochs(stop)
        if stop.signum is None and self.validated_at != self.step:
            self.validate()
        self.save()
        self.finish()
        if stop.signum is not None:
            if env.is_main:
                print(f"[train] stopped by signal {stop.signum} at step {self.step} (weights written); "
                      "continue with the same command plus --resume", file=sys.stderr)
            return TrainResult(self.metrics, self.step, stop.signum)
        return TrainResult(self.metrics, self.step)

    def run_epochs(self, stop: StopSignals) -> None:
        """The training loop proper: epochs of steps, each epoch ending in validation and
        a checkpoint; returns at config.epochs, config.max_steps or a stop signal."""
        c, env = self.config, self.env
        while self.epoch < c.epochs and not self.reached_max_steps():
            self.sampler.set_epoch(self.epoch, self.batch_in_epoch)
            bar = tqdm(total=self.sampler.steps_per_epoch, initial=self.batch_in_epoch,
                       desc=f"epoch {self.epoch + 1}/{c.epochs}", file=sys.stderr,
                       disable=not (env.is_main and c.progress), dynamic_ncols=True)
            loss_sum, since, since_step = torch.zeros((), device=env.device), time.perf_counter(), self.step
            for batch in self.loader:
                loss_sum += self.train_step(batch)
                bar.update(1)
                if self.step % c.log_every == 0:
                    self.log_training(loss_sum, self.step - since_step, time.perf_counter() - since, bar)
                    loss_sum.zero_()
                    since, since_step = time.perf_counter(), self.step
                if stop.signum is not None or self.reached_max_steps():
                    break
                if c.checkpoint_every and self.step % c.checkpoint_every == 0:
                    self.save()
            bar.close()
            if self.batch_in_epoch < self.sampler.steps_per_epoch:
                break  # stopped inside the epoch
            self.validate()
            self.epoch, self.batch_in_epoch = self.epoch + 1, 0
            self.save()

    def finish(self) -> None:
        """Rank 0: curves.png and the shipped weights <task>.pt with their meta."""
        c = self.config
        if self.env.is_main:
            plot_training_curves(self.out / "log.csv", self.out / "curves.png", self.task.metric_name)
            with self.evaluated_weights():
                weights = save_weights(self.out / f"{c.task}.pt", self.weights_model(), c.task, self.weights_meta())
            best = {"best_weights": str(self.out / f"{c.task}-best.pt"), "best_step": self.best["step"],
                    f"best_{self.task.metric_name}": self.best["val_metric"]} if self.best else {}
            print(json.dumps({"task": c.task, "steps": self.step, "weights": str(weights),
                              self.task.metric_name: self.metrics.get("val_metric"), **best}))
        barrier(self.env)


def initial_weights(config: TrainConfig) -> torch.nn.Module:
    """The float32 network stored in config.init_weights; ConfigError if it is unusable."""
    try:
        model, _ = load_weights(config.init_weights, expected_kind=config.task)
    except CheckpointError as err:
        raise ConfigError(f"--init-weights: {err}") from None
    return model.float()


def gradients_are_finite(model: torch.nn.Module) -> bool:
    """True when every gradient of the model's parameters is finite (or absent)."""
    return all(bool(torch.isfinite(p.grad).all()) for p in model.parameters() if p.grad is not None)


def check_run_folder(out: Path, config: TrainConfig) -> None:
    """ConfigError when --out cannot hold this run: it or a folder above it is a file, or it
    holds another run (a checkpoint.pt) that neither --resume nor --overwrite names;
    OutputError when a file the run writes is its --init-weights."""
    written = (CHECKPOINT_NAME, f"{config.task}.pt", f"{config.task}-best.pt")
    check_outputs({"--init-weights": config.init_weights}, {f"--out {name}": out / name for name in written})
    blocking = next((p for p in (out, *out.parents) if p.exists() and not p.is_dir()), None)
    if blocking is not None:
        raise ConfigError(f"--out {out}: {blocking} is a file, not a folder; give a folder for the run")
    if (out / CHECKPOINT_NAME).exists() and not (config.resume or config.overwrite):
        raise ConfigError(f"--out {out} already holds a run ({CHECKPOINT_NAME}): continue it with --resume, "
                          "replace it with --overwrite, or give another --out")


def train(config: TrainConfig, train_source=None, val_source=None, command: str = "") -> TrainResult:
    """Run (or resume) the training described by ``config``.

    train_source / val_source: optional ready sources (len + getitem -> Sample) that
    replace config.data / config.val_data. Raises ConfigError, DataError or ResumeError
    for unusable input.
    """
    env = setup_distributed(config.device)
    trainer = None
    try:
        trainer = Trainer(config, env, train_source, val_source, command)
        return trainer.fit()
    finally:
        if trainer is not None:
            stop_workers(trainer.loader)
            stop_workers(trainer.val_loader)
        cleanup(env)


@run_cli
def main(argv: list[str] | None = None) -> int:
    """CLI entry point; returns the exit status: 0 done, 2 unusable input, 128 + signal
    number when SIGINT / SIGTERM stopped the run (its checkpoint is written)."""
    argv = sys.argv[1:] if argv is None else argv
    config = parse_config(argv)
    result = train(config, command="python -m training.train " + " ".join(argv))
    return 128 + result.stopped_by_signal if result.stopped_by_signal else 0


if __name__ == "__main__":
    sys.exit(main())
