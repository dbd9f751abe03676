"""Fine-tuning with each BatchNorm folded into the convolution before it (``--fold-bn``).

With its statistics frozen, a BatchNorm after a convolution is a per-channel affine map,
``scale * x + shift`` with ``scale = gamma / sqrt(var + eps)`` and ``shift = beta - mean *
scale``; multiplying the convolution's weights by ``scale`` and giving it the bias
``shift`` computes the same function with no BatchNorm left, so a training step skips its
forward and backward passes (a fifth of a landmark-network step on a CPU). What trains is
then the folded convolution; the statistics stay those of the initial weights, as in
fine-tuning with frozen BatchNorm, which is why folding needs trained weights to start from.

Weights files keep the networks' own layout: ``standard_state_dict`` turns a folded state
dict back into it, each BatchNorm holding the identity statistics (mean 0, variance
``1 - eps``, gamma 1) and the folded bias as its beta, so every reader of weights files
(export, evaluation, shipping) sees an ordinary network.

    pairs = fold_batchnorm(model)          # in place; list of FoldedPair
    ...train model...
    save(standard_state_dict(model.state_dict(), pairs))
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn


@dataclass(frozen=True)
class FoldedPair:
    """A convolution and the BatchNorm2d folded into it, by module path (``state_dict`` names)."""

    conv: str
    norm: str
    eps: float
    conv_had_bias: bool


def _foldable(conv: nn.Module, norm: nn.Module) -> bool:
    """Whether norm, right after conv in the same container, can be folded into it."""
    if not isinstance(norm, nn.BatchNorm2d) or not norm.affine or norm.running_var is None:
        return False
    if isinstance(conv, nn.ConvTranspose2d):
        return conv.groups == 1 and conv.out_channels == norm.num_features
    return isinstance(conv, nn.Conv2d) and conv.out_channels == norm.num_features


@torch.no_grad()
def _absorb(conv: nn.Conv2d | nn.ConvTranspose2d, norm: nn.BatchNorm2d) -> None:
    """Scale conv's weights and set its bias so that conv alone computes norm(conv(x)) in eval mode."""
    scale = norm.weight / torch.sqrt(norm.running_var + norm.eps)
    shift = norm.bias - norm.running_mean * scale
    axis = 1 if isinstance(conv, nn.ConvTranspose2d) else 0  # weight layout (in, out, k, k) / (out, in, k, k)
    shape = [1] * conv.weight.dim()
    shape[axis] = -1
    conv.weight.mul_(scale.reshape(shape))
    bias = shift if conv.bias is None else conv.bias * scale + shift
    conv.bias = nn.Parameter(bias.clone())


def fold_batchnorm(model: nn.Module) -> list[FoldedPair]:
    """Fold, in place, every BatchNorm2d that directly follows a Conv2d / ConvTranspose2d
    (groups 1) in the same container; each folded BatchNorm becomes nn.Identity. Other
    BatchNorms stay as they are. Returns the folded pairs, in module order."""
    found = []
    for path, parent in model.named_modules():
        names = list(parent._modules)
        for first, second in zip(names, names[1:]):
            conv, norm = parent._modules[first], parent._modules[second]
            if conv is not None and norm is not None and _foldable(conv, norm):
                found.append((path, parent, first, second))
    pairs = []
    for path, parent, first, second in found:
        conv, norm = parent._modules[first], parent._modules[second]
        had_bias = conv.bias is not None
        _absorb(conv, norm)
        parent._modules[second] = nn.Identity()
        prefix = f"{path}." if path else ""
        pairs.append(FoldedPair(prefix + first, prefix + second, norm.eps, had_bias))
    return pairs


def standard_state_dict(folded: dict[str, torch.Tensor], pairs: list[FoldedPair]) -> dict[str, torch.Tensor]:
    """The state dict of the unfolded network that computes what the folded state dict does
    (in eval mode): each pair's BatchNorm gets identity statistics and the folded bias."""
    state = dict(folded)
    for pair in pairs:
        bias = state.pop(f"{pair.conv}.bias")
        if pair.conv_had_bias:
            state[f"{pair.conv}.bias"] = torch.zeros_like(bias)
        state[f"{pair.norm}.weight"] = torch.ones_like(bias)
        state[f"{pair.norm}.bias"] = bias.clone()
        state[f"{pair.norm}.running_mean"] = torch.zeros_like(bias)
        state[f"{pair.norm}.running_var"] = torch.full_like(bias, 1.0 - pair.eps)
        state[f"{pair.norm}.num_batches_tracked"] = torch.zeros((), dtype=torch.long)
    return state
