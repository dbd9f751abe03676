"""Training speed of the two networks: forward + backward + Adam step, images per second.

    python benchmarks/train_speed.py [--threads 1] [--steps 6] [--kinds landmarks,detector] [--json out.json]

For each network (default architectures, channels_last, random input of the training
batch size: 32 crops / 16 frames) and each setting (float32; bfloat16 autocast as
``training.train --cpu-amp`` runs it; float32 with BatchNorm folded into the convolutions
as ``--fold-bn`` trains; folded and with the high-resolution front frozen as ``--fold-bn
--freeze-early`` trains), times ``--steps`` training steps after one untimed warm-up step
and prints the median images per second and each setting's ratio to float32. The settings
take their steps in turn (one step of each, then the next round), so that a change in the
machine's load falls on all of them alike. The loss is the mean of the outputs: the step's
cost does not depend on it. Machines here are shared: quote medians, compare the ratios
measured in one run.
"""

from __future__ import annotations

import argparse
import copy
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from runtime.errors import interruptible_imports, run_cli  # noqa: E402

with interruptible_imports(__name__):
    import torch

    from models.detector import DetectorNet
    from models.landmark_net import LandmarkNet
    from runtime.json_report import write_json
    from training.batchnorm_folding import fold_batchnorm
    from training.layer_freezing import freeze_early_layers
    from training.train_config import TrainConfig
    from training.loops.tasks import autocast

NETWORKS = {"landmarks": (LandmarkNet, 32), "detector": (DetectorNet, 16)}


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    parser.add_argument("--steps", type=int, default=6, help="timed training steps per setting")
    parser.add_argument("--kinds", default="landmarks,detector", help="comma-separated networks")
    parser.add_argument("--json", type=Path, help="also write the figures here")
    args = parser.parse_args(argv)
    unknown = set(args.kinds.split(",")) - set(NETWORKS)
    if unknown:
        parser.error(f"--kinds: unknown {sorted(unknown)}; choose from {sorted(NETWORKS)}")
    if args.steps < 1 or args.threads < 1:
        parser.error("--steps and --threads must be at least 1")
    return args


SETTINGS = ("fp32", "bf16", "fold_bn", "fold_bn_freeze")
"""Setting names, as the JSON report keys them; each but fp32 also gets ``NAME_over_fp32``."""


class TimedSetting:
    """One network in one setting, with its own optimiser: step() times a training step."""

    def __init__(self, model: torch.nn.Module, bf16: bool) -> None:
        self.model, self.config = model, TrainConfig(cpu_amp=bf16)
        self.optimizer = torch.optim.Adam(model.parameters(), lr=1e-4)

    def step(self, batch: torch.Tensor) -> float:
        """Wall seconds of one forward + backward + Adam step on batch (B, 3, 256, 256)."""
        start = time.perf_counter()
        with autocast(torch.device("cpu"), self.config):
            out = self.model(batch)
        outputs = out if isinstance(out, (tuple, list)) else [out]
        loss = sum(o.float().mean() for o in outputs)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()
        return time.perf_counter() - start


def step_seconds(model: torch.nn.Module, batch: torch.Tensor, bf16: bool, steps: int) -> list[float]:
    """Wall seconds of each of ``steps`` training steps of one setting, after one warm-up step
    (benchmarks/detector_capacity.py times its widths so)."""
    setting = TimedSetting(model, bf16)
    return [setting.step(batch) for _ in range(steps + 1)][1:]


def settings_of(model: torch.nn.Module) -> dict[str, TimedSetting]:
    """The SETTINGS of one network (train mode, channels_last), each on its own copy."""
    folded = copy.deepcopy(model)
    fold_batchnorm(folded)
    frozen = copy.deepcopy(folded)
    freeze_early_layers(frozen)
    return {"fp32": TimedSetting(model, False), "bf16": TimedSetting(copy.deepcopy(model), True),
            "fold_bn": TimedSetting(folded, False), "fold_bn_freeze": TimedSetting(frozen, False)}


@run_cli
def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    report = {"threads": args.threads, "steps": args.steps}
    for kind in args.kinds.split(","):
        make, batch_size = NETWORKS[kind]
        settings = settings_of(make().to(memory_format=torch.channels_last).train())
        batch = torch.rand(batch_size, 3, 256, 256).contiguous(memory_format=torch.channels_last)
        seconds = {name: [] for name in settings}
        for round_index in range(args.steps + 1):
            for name, setting in settings.items():
                elapsed = setting.step(batch)
                if round_index:
                    seconds[name].append(elapsed)
        figures = {f"{name}_images_per_s": round(batch_size / statistics.median(s), 2) for name, s in seconds.items()}
        for name in SETTINGS[1:]:
            figures[f"{name}_over_fp32"] = round(figures[f"{name}_images_per_s"] / figures["fp32_images_per_s"], 3)
        report[kind] = figures
        print(f"{kind:10s} batch {batch_size}: fp32 {figures['fp32_images_per_s']:.1f} img/s, "
              + ", ".join(f"{name.replace('_', '-')} {figures[name + '_images_per_s']:.1f} img/s "
                          f"(x{figures[name + '_over_fp32']:.2f})" for name in SETTINGS[1:]), flush=True)
    if args.json:
        write_json(args.json, report, f"--json {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
