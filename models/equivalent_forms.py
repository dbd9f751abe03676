"""Other forms of the networks that compute the same outputs: candidates for faster exports.

- ``SubPixelDeconv``: a ConvTranspose2d(kernel 4, stride 2, padding 1) written as four
  2x2 convolutions, one per output phase (even/odd row x even/odd column), interleaved by
  a pixel shuffle. It does the same multiply-adds as the transposed convolution, through
  the plain convolution kernels instead.
- ``RawImageInput``: a network that takes the raw image, (B, H, W, 3) uint8 BGR as
  OpenCV gives it, and does the channel order, the float conversion and the
  normalisation of models/conventions.py inside the graph, so that the caller passes its
  image buffer as it is.

benchmarks/graph_variants.py exports them from the shipped weights and times them against
the shipped form; the shipped exports keep the plain form unless a variant is faster.
"""

from __future__ import annotations

import copy

import torch
import torch.nn.functional as F
from torch import nn

from models import conventions

PHASE_TAPS = {0: {0: 3, 1: 1}, 1: {1: 2, 2: 0}}
"""For output phase a (output index 2m + a) of a stride-2, padding-1, 4-tap transposed
convolution: input offset + 1 (0: m - 1, 1: m, 2: m + 1) -> the kernel tap it is weighted by."""


class SubPixelDeconv(nn.Module):
    """The same function as ``deconv`` (ConvTranspose2d, kernel 4, stride 2, padding 1, no
    groups or dilation), as four 2x2 convolutions and a pixel shuffle.

    forward(x): (B, Cin, H, W) -> (B, Cout, 2H, 2W), equal to deconv(x) up to float rounding.
    """

    def __init__(self, deconv: nn.ConvTranspose2d) -> None:
        super().__init__()
        if (deconv.kernel_size, deconv.stride, deconv.padding, deconv.groups, deconv.dilation,
                deconv.output_padding) != ((4, 4), (2, 2), (1, 1), 1, (1, 1), (0, 0)):
            raise ValueError(f"SubPixelDeconv rewrites ConvTranspose2d(4, stride 2, padding 1) only, not {deconv}")
        weight = deconv.weight.detach()  # (Cin, Cout, 4, 4)
        phases, pads = [], []
        for a in (0, 1):
            for b in (0, 1):
                rows, cols = sorted(PHASE_TAPS[a].items()), sorted(PHASE_TAPS[b].items())
                kernel = torch.stack([torch.stack([weight[:, :, ki, kj] for _, kj in cols], -1) for _, ki in rows], -2)
                phases.append(kernel.permute(1, 0, 2, 3).contiguous())  # (Cout, Cin, 2, 2)
                pads.append((1 - b, b, 1 - a, a))  # F.pad order: left, right, top, bottom
        self.weights = nn.Parameter(torch.stack(phases, 1).flatten(0, 1))  # (Cout * 4, Cin, 2, 2), phase-minor
        self.bias = None if deconv.bias is None else nn.Parameter(deconv.bias.detach().repeat_interleave(4))
        self.pads = pads
        self.out_channels = deconv.out_channels

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        per_phase = self.weights.view(self.out_channels, 4, *self.weights.shape[1:])
        outputs = [F.conv2d(F.pad(x, pad), per_phase[:, phase]) for phase, pad in enumerate(self.pads)]
        stacked = torch.stack(outputs, 2).flatten(1, 2)  # (B, Cout * 4, H, W), phase-minor
        if self.bias is not None:
            stacked = stacked + self.bias.view(1, -1, 1, 1)
        return F.pixel_shuffle(stacked, 2)


def with_subpixel_decoder(model: nn.Module) -> nn.Module:
    """A copy of ``model`` whose ConvTranspose2d(4, stride 2, padding 1) layers are SubPixelDeconv."""
    rewritten = copy.deepcopy(model)
    targets = [(name, module) for name, module in rewritten.named_modules() if isinstance(module, nn.ConvTranspose2d)]
    for name, module in targets:
        parent_name, _, child = name.rpartition(".")
        setattr(rewritten.get_submodule(parent_name) if parent_name else rewritten, child, SubPixelDeconv(module))
    return rewritten


class RawImageInput(nn.Module):
    """``network`` taking the raw image.

    forward(image): (B, H, W, 3) uint8 BGR -> network((image in conventions.COLOR_ORDER,
    float32, (pixel - PIXEL_MEAN) / PIXEL_STD, NCHW)). ``example`` is a zero image of the
    input size, for export.
    """

    def __init__(self, network: nn.Module) -> None:
        super().__init__()
        self.network = network
        std = torch.tensor(conventions.PIXEL_STD, dtype=torch.float32)
        mean = torch.tensor(conventions.PIXEL_MEAN, dtype=torch.float32)
        self.register_buffer("scale", (1.0 / std).view(1, 3, 1, 1))
        self.register_buffer("shift", (-mean / std).view(1, 3, 1, 1))
        self.reverse_channels = conventions.COLOR_ORDER == "RGB"
        self.example = torch.zeros(1, conventions.INPUT_SIZE, conventions.INPUT_SIZE, 3, dtype=torch.uint8)

    def forward(self, image: torch.Tensor):
        planes = image.permute(0, 3, 1, 2)
        if self.reverse_channels:
            planes = planes.flip(1)
        return self.network(planes.float() * self.scale + self.shift)
