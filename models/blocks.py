"""Building blocks shared by the landmark network and the detector.

All blocks keep the layout NCHW and are plain PyTorch modules that export to ONNX as
Conv / Relu / Clip / MaxPool / ConvTranspose / Resize / Add nodes (the exporter folds
BatchNorm into the convolutions; onnxruntime fuses Conv + Add + ReLU at load time).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn


class ConvBNReLU(nn.Sequential):
    """k x k convolution + BatchNorm + optional ReLU (ReLU6 when ``relu6``).

    groups == in_ch makes it a depthwise convolution.
    """

    def __init__(self, in_ch: int, out_ch: int, kernel: int = 3, stride: int = 1,
                 groups: int = 1, act: bool = True, relu6: bool = False) -> None:
        layers: list[nn.Module] = [
            nn.Conv2d(in_ch, out_ch, kernel, stride, kernel // 2, groups=groups, bias=False),
            nn.BatchNorm2d(out_ch),
        ]
        if act:
            layers.append(nn.ReLU6(inplace=True) if relu6 else nn.ReLU(inplace=True))
        super().__init__(*layers)


class SeparableConv(nn.Sequential):
    """Depthwise separable convolution: depthwise k x k (stride) then pointwise 1x1 + BN.

    No activation at the end, so it can be the residual branch of a block.
    """

    def __init__(self, in_ch: int, out_ch: int, kernel: int = 3, stride: int = 1) -> None:
        super().__init__(
            nn.Conv2d(in_ch, in_ch, kernel, stride, kernel // 2, groups=in_ch, bias=False),
            nn.BatchNorm2d(in_ch),
            nn.Conv2d(in_ch, out_ch, 1, bias=False),
            nn.BatchNorm2d(out_ch),
        )


class ResidualBlock(nn.Module):
    """Skip connection around a depthwise separable convolution: relu(x + sep(x)).

    x: (B, C, H, W) -> (B, C, H, W).
    """

    def __init__(self, channels: int, kernel: int = 3) -> None:
        super().__init__()
        self.branch = SeparableConv(channels, channels, kernel)
        self.act = nn.ReLU(inplace=True)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.act(x + self.branch(x))


class DownsampleBlock(nn.Module):
    """Halve the resolution and change the width, with a skip connection.

    Branch: depthwise k x k stride 2 + pointwise 1x1 to out_ch. Skip: 2x2 max-pool, then
    a 1x1 convolution + BN when out_ch != in_ch. x: (B, in_ch, H, W) -> (B, out_ch, H/2, W/2);
    H, W even. (A 1x1 projection rather than zero channel padding keeps the whole block
    in onnxruntime's blocked NCHWc layout, where Pad would force layout reorders.)
    """

    def __init__(self, in_ch: int, out_ch: int, kernel: int = 3) -> None:
        super().__init__()
        self.branch = SeparableConv(in_ch, out_ch, kernel, stride=2)
        self.pool = nn.MaxPool2d(2, 2)
        self.project = ConvBNReLU(in_ch, out_ch, 1, act=False) if out_ch != in_ch else nn.Identity()
        self.act = nn.ReLU(inplace=True)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.act(self.branch(x) + self.project(self.pool(x)))


class DownStage(nn.Module):
    """Downsampling module of the paper's Fig. (b): DownsampleBlock + ResidualBlock x repeats.

    x: (B, in_ch, H, W) -> (B, out_ch, H/2, W/2).
    """

    def __init__(self, in_ch: int, out_ch: int, repeats: int = 4, kernel: int = 3) -> None:
        super().__init__()
        self.down = DownsampleBlock(in_ch, out_ch, kernel)
        self.blocks = nn.Sequential(*[ResidualBlock(out_ch, kernel) for _ in range(repeats)])

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.blocks(self.down(x))


class UpStage(nn.Module):
    """Upsampling module of the paper's Fig. (c): residual blocks, a 1x1 convolution
    and a x2 bilinear resize, added to the skip connection from the encoder.

    x: (B, in_ch, H, W), skip: (B, out_ch, 2H, 2W) -> (B, out_ch, 2H, 2W).
    """

    def __init__(self, in_ch: int, out_ch: int, repeats: int = 1, kernel: int = 3) -> None:
        super().__init__()
        self.blocks = nn.Sequential(*[ResidualBlock(in_ch, kernel) for _ in range(repeats)])
        self.project = ConvBNReLU(in_ch, out_ch, 1, act=False)
        self.act = nn.ReLU(inplace=True)

    def forward(self, x: torch.Tensor, skip: torch.Tensor) -> torch.Tensor:
        up = F.interpolate(self.project(self.blocks(x)), scale_factor=2.0,
                           mode="bilinear", align_corners=False)
        return self.act(up + skip)


class InvertedResidual(nn.Module):
    """MobileNetV2 inverted residual: 1x1 expand (ReLU6), depthwise 3x3 (ReLU6), 1x1 linear
    projection; identity skip when stride 1 and in_ch == out_ch.

    x: (B, in_ch, H, W) -> (B, out_ch, H/stride, W/stride).
    """

    def __init__(self, in_ch: int, out_ch: int, stride: int, expand: int) -> None:
        super().__init__()
        hidden = in_ch * expand
        layers: list[nn.Module] = []
        if expand != 1:
            layers.append(ConvBNReLU(in_ch, hidden, 1, relu6=True))
        layers += [
            ConvBNReLU(hidden, hidden, 3, stride, groups=hidden, relu6=True),
            ConvBNReLU(hidden, out_ch, 1, act=False),
        ]
        self.body = nn.Sequential(*layers)
        self.use_skip = stride == 1 and in_ch == out_ch

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        out = self.body(x)
        return x + out if self.use_skip else out
