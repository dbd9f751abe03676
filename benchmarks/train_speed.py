"""Training speed of the two networks: forward + backward + Adam step, images per second.

    python benchmarks/train_speed.py [--threads 1] [--steps 6] [--kinds landmarks,detector] [--json out.json]

For each network (default architectures, channels_last, random input of the training
batch size: 32 crops / 16 frames) and each setting (float32; bfloat16 autocast as
``training.train --cpu-amp`` runs it; float32 with BatchNorm folded into the convolutions
as ``--fold-bn`` trains), times ``--steps`` training steps after one untimed warm-up step
and prints the median images per second and each setting's ratio to float32.
The loss is the mean of the outputs: the step's cost does not depend on it. Machines
here are shared: quote medians, compare the ratio measured in one run.
"""

from __future__ import annotations

import argparse
import copy
import json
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
    from training.batchnorm_folding import fold_batchnorm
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


def step_seconds(model: torch.nn.Module, batch: torch.Tensor, bf16: bool, steps: int) -> list[float]:
    """Wall seconds of each of ``steps`` training steps (after one warm-up step)."""
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-4)
    config, cpu = TrainConfig(cpu_amp=bf16), torch.device("cpu")
    times = []
    for i in range(steps + 1):
        start = time.perf_counter()
        with autocast(cpu, config):
            out = model(batch)
        outputs = out if isinstance(out, (tuple, list)) else [out]
        loss = sum(o.float().mean() for o in outputs)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        if i:
            times.append(time.perf_counter() - start)
    return times


@run_cli
def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    report = {"threads": args.threads, "steps": args.steps}
    for kind in args.kinds.split(","):
        make, batch_size = NETWORKS[kind]
        model = make().to(memory_format=torch.channels_last).train()
        batch = torch.rand(batch_size, 3, 256, 256).contiguous(memory_format=torch.channels_last)
        folded = copy.deepcopy(model)
        fold_batchnorm(folded)
        figures = {}
        for name, network, bf16 in (("fp32", model, False), ("bf16", model, True), ("fold_bn", folded, False)):
            median = statistics.median(step_seconds(network, batch, bf16, args.steps))
            figures[f"{name}_images_per_s"] = round(batch_size / median, 2)
        for name in ("bf16", "fold_bn"):
            figures[f"{name}_over_fp32"] = round(figures[f"{name}_images_per_s"] / figures["fp32_images_per_s"], 3)
        report[kind] = figures
        print(f"{kind:10s} batch {batch_size}: fp32 {figures['fp32_images_per_s']:.1f} img/s, "
              f"bf16 {figures['bf16_images_per_s']:.1f} img/s (x{figures['bf16_over_fp32']:.2f}), "
              f"fold-bn {figures['fold_bn_images_per_s']:.1f} img/s (x{figures['fold_bn_over_fp32']:.2f})", flush=True)
    if args.json:
        args.json.write_text(json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
