"""Parameter and multiply-accumulate (MAC) counts of a network, measured with forward hooks.

MACs are counted for Conv2d, ConvTranspose2d and Linear layers (the layers that carry
almost all the arithmetic); BatchNorm, activations, pooling, resize and additions are
not counted.
"""

from __future__ import annotations

import torch
from torch import nn


def count_parameters(model: nn.Module) -> int:
    """Number of parameters (trainable or not) of ``model``; buffers are not counted."""
    return sum(p.numel() for p in model.parameters())


def _layer_macs(module: nn.Module, inputs: tuple[torch.Tensor, ...], output: torch.Tensor) -> int:
    """MACs of one Conv2d / ConvTranspose2d / Linear call with these input/output tensors."""
    if isinstance(module, nn.Conv2d):
        kh, kw = module.kernel_size
        per_output = (module.in_channels // module.groups) * kh * kw
        return output.numel() * per_output
    if isinstance(module, nn.ConvTranspose2d):
        kh, kw = module.kernel_size
        per_input = (module.out_channels // module.groups) * kh * kw
        return inputs[0].numel() * per_input
    if isinstance(module, nn.Linear):
        return output.numel() * module.in_features
    return 0


def count_macs(model: nn.Module, example: torch.Tensor) -> int:
    """MACs of one forward pass of ``model`` on ``example`` (e.g. a (1, 3, 256, 256) tensor).

    Returns the integer total over Conv2d, ConvTranspose2d and Linear layers.
    """
    total = 0

    def hook(module: nn.Module, inputs: tuple[torch.Tensor, ...], output: torch.Tensor) -> None:
        nonlocal total
        total += _layer_macs(module, inputs, output)

    handles = [m.register_forward_hook(hook) for m in model.modules()
               if isinstance(m, (nn.Conv2d, nn.ConvTranspose2d, nn.Linear))]
    try:
        with torch.no_grad():
            model(example)
    finally:
        for handle in handles:
            handle.remove()
    return total
