"""FastHand hand detector: MobileNetV2 backbone + SSDLite head, one class (hand).

    image (B, 3, 256, 256) -> MobileNetV2 (width multiplier ``width``)
        stride 8  (32x32)  output of the 32-channel stage, fused with the upsampled
                           stride-16 features (a one-step feature pyramid for small hands)
        stride 16 (16x16)  output of the 96-channel stage
        stride 32 (8x8)    output of the 320-channel stage + 1x1 conv to last_channels
        stride 64 (4x4), 128 (2x2), 256 (1x1)   SSDLite extra blocks (one per extra_channels entry)
    -> per level SSDLite predictors (depthwise 3x3 + 1x1) for box deltas and logits
    -> forward_raw: deltas (B, N, 4), logits (B, N)
    -> forward: boxes (B, N, 4) normalised x1, y1, x2, y2 and scores (B, N) sigmoid.

Anchors, box encoding and decoding live in models/anchors.py (re-exported here); the
decoding is part of the exported graph so the runtime needs no anchor code.

The default width 0.5 (0.67 M parameters, 123 M MACs) keeps the detector under 4 ms on
onnxruntime's CPU provider even when only one of two cores is free; width 1.0 is the
paper's backbone, at about twice the latency (time both with benchmarks/model_speed.py).
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

from models.anchors import decode_boxes, default_levels, encode_boxes, make_anchors
from models.blocks import ConvBNReLU, InvertedResidual
from models.conventions import INPUT_SIZE

__all__ = ["DetectorNet", "decode_boxes", "encode_boxes"]

MOBILENET_V2_STAGES = ((1, 16, 1, 1), (6, 24, 2, 2), (6, 32, 3, 2), (6, 64, 4, 2),
                       (6, 96, 3, 1), (6, 160, 3, 2), (6, 320, 1, 1))
"""MobileNetV2 stages as (expansion t, channels c, repeats n, first stride s)."""

FEATURE_STAGES = (2, 4, 6)
"""Indices of the stages whose outputs feed the head (strides 8, 16 and 32)."""


def round_channels(channels: float, divisor: int = 8) -> int:
    """Round a scaled channel count to a multiple of ``divisor`` (never below 90% of it)."""
    rounded = max(divisor, int(channels + divisor / 2) // divisor * divisor)
    return rounded + divisor if rounded < 0.9 * channels else rounded


class MobileNetV2Features(nn.Module):
    """MobileNetV2 trunk returning the stride-8, 16 and 32 feature maps.

    x (B, 3, H, W) -> list of 3 tensors (B, C_k, H / s_k, W / s_k); channel counts in
    ``out_channels``.
    """

    def __init__(self, width: float) -> None:
        super().__init__()
        in_ch = round_channels(32 * width)
        self.stem = ConvBNReLU(3, in_ch, 3, stride=2, relu6=True)
        self.stages = nn.ModuleList()
        self.out_channels: list[int] = []
        for index, (t, c, n, s) in enumerate(MOBILENET_V2_STAGES):
            out_ch = round_channels(c * width)
            blocks = [InvertedResidual(in_ch if i == 0 else out_ch, out_ch, s if i == 0 else 1, t)
                      for i in range(n)]
            self.stages.append(nn.Sequential(*blocks))
            if index in FEATURE_STAGES:
                self.out_channels.append(out_ch)
            in_ch = out_ch

    def forward(self, x: torch.Tensor) -> list[torch.Tensor]:
        features = []
        x = self.stem(x)
        for index, stage in enumerate(self.stages):
            x = stage(x)
            if index in FEATURE_STAGES:
                features.append(x)
        return features


class ExtraBlock(nn.Sequential):
    """SSDLite extra layer: 1x1 reduce to out_ch / 2, depthwise 3x3 stride 2, 1x1 to out_ch."""

    def __init__(self, in_ch: int, out_ch: int) -> None:
        mid = out_ch // 2
        super().__init__(
            ConvBNReLU(in_ch, mid, 1, relu6=True),
            ConvBNReLU(mid, mid, 3, stride=2, groups=mid, relu6=True),
            ConvBNReLU(mid, out_ch, 1, relu6=True),
        )


class SmallHandFusion(nn.Module):
    """Stride-8 features enriched with context from stride 16 (one top-down pyramid step).

    relu6(BN(1x1(f8)) + upsample2x(BN(1x1(f16)))): f8 (B, c8, H, W), f16 (B, c16, H/2, W/2)
    -> (B, out_ch, H, W).
    """

    def __init__(self, c8: int, c16: int, out_ch: int) -> None:
        super().__init__()
        self.lateral = ConvBNReLU(c8, out_ch, 1, act=False)
        self.top_down = ConvBNReLU(c16, out_ch, 1, act=False)
        self.act = nn.ReLU6(inplace=True)

    def forward(self, f8: torch.Tensor, f16: torch.Tensor) -> torch.Tensor:
        up = F.interpolate(self.top_down(f16), scale_factor=2.0, mode="nearest")
        return self.act(self.lateral(f8) + up)


class Predictor(nn.Sequential):
    """SSDLite predictor: depthwise 3x3 + BN + ReLU6, then 1x1 conv (with bias) to out_ch."""

    def __init__(self, in_ch: int, out_ch: int) -> None:
        super().__init__(
            ConvBNReLU(in_ch, in_ch, 3, groups=in_ch, relu6=True),
            nn.Conv2d(in_ch, out_ch, 1),
        )


class DetectorNet(nn.Module):
    """One-class SSDLite detector on a MobileNetV2 backbone.

    Constructor keyword arguments (JSON-serialisable, stored as ``arch`` in checkpoints):
        width: MobileNetV2 width multiplier (1.0 = the paper's backbone).
        last_channels: width of the 1x1 conv after the last MobileNetV2 stage (stride 32).
        small_channels: width of the fused stride-8 features (SmallHandFusion).
        extra_channels: widths of the extra blocks, each halving the resolution (strides 64,
            128, 256 for three entries; the number of entries sets the number of levels).
        min_anchor: smallest anchor side in input pixels (hands from ~12 px).
        ratios: aspect ratios (w / h) of the small anchor of every level.
        prior: initial hand probability of every anchor (classification bias init).
        input_size: input side in pixels (256).

    Attribute ``arch``: the constructor arguments as a JSON-serialisable dict.
    Other attributes: ``arch``; ``strides``, the feature-map strides (default 8 ... 256, i.e.
    32x32 down to 1x1 cells for a 256 input). Buffer ``anchors`` (N, 4) float32 normalised
    (cx, cy, w, h), see models/anchors.py.
    """

    def __init__(self, width: float = 0.5, last_channels: int = 256, small_channels: int = 64,
                 extra_channels: tuple[int, int, int] | list[int] = (256, 128, 128),
                 min_anchor: float = 12.0,
                 ratios: tuple[float, ...] | list[float] = (1.0, 0.5, 2.0),
                 prior: float = 0.01, input_size: int = INPUT_SIZE) -> None:
        super().__init__()
        self.arch = {"width": width, "last_channels": last_channels, "small_channels": small_channels,
                     "extra_channels": list(extra_channels), "min_anchor": min_anchor,
                     "ratios": list(ratios), "prior": prior, "input_size": input_size}
        self.strides = tuple([8, 16, 32] + [64 * 2 ** k for k in range(len(extra_channels))])
        if input_size % self.strides[-1]:
            raise ValueError(f"input_size {input_size} must be a multiple of {self.strides[-1]}")
        self.input_size = input_size
        self.backbone = MobileNetV2Features(width)
        c8, c16, c32 = self.backbone.out_channels
        self.small = SmallHandFusion(c8, c16, small_channels)
        self.last = ConvBNReLU(c32, last_channels, 1, relu6=True)
        widths = [last_channels, *extra_channels]
        self.extras = nn.ModuleList([ExtraBlock(i, o) for i, o in zip(widths[:-1], widths[1:])])
        levels = default_levels(input_size, self.strides, float(min_anchor), tuple(ratios))
        self.anchors_per_cell = len(levels[0].shapes)
        a = self.anchors_per_cell
        level_channels = (small_channels, c16, *widths)
        self.box_heads = nn.ModuleList([Predictor(c, a * 4) for c in level_channels])
        self.score_heads = nn.ModuleList([Predictor(c, a) for c in level_channels])
        for head in self.score_heads:
            nn.init.constant_(head[-1].bias, -math.log((1.0 - prior) / prior))
        self.register_buffer("anchors", make_anchors(levels, input_size), persistent=False)

    def early_layers(self) -> list[nn.Module]:
        """The high-resolution front that fine-tuning may freeze (training.layer_freezing): the
        stem and the first two MobileNetV2 stages, every layer that runs at stride 2 or 4
        (1% of the parameters, a third of a --fold-bn training step's time)."""
        return [self.backbone.stem, *self.backbone.stages[:2]]

    def _levels(self, x: torch.Tensor) -> list[torch.Tensor]:
        """Feature maps of the six levels (strides 8 ... 256) for input x (B, 3, S, S)."""
        f8, f16, f32 = self.backbone(x)
        levels = [self.small(f8, f16), f16, self.last(f32)]
        for extra in self.extras:
            levels.append(extra(levels[-1]))
        return levels

    def forward_raw(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Training outputs: x (B, 3, S, S) -> deltas (B, N, 4) and logits (B, N), anchor order."""
        deltas, logits = [], []
        b = x.shape[0]
        for feature, box_head, score_head in zip(self._levels(x), self.box_heads, self.score_heads):
            deltas.append(box_head(feature).permute(0, 2, 3, 1).reshape(b, -1, 4))
            logits.append(score_head(feature).permute(0, 2, 3, 1).reshape(b, -1))
        return torch.cat(deltas, dim=1), torch.cat(logits, dim=1)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Exported outputs: x (B, 3, S, S) -> boxes (B, N, 4) normalised x1, y1, x2, y2 in
        [0, 1] and scores (B, N) hand probabilities."""
        deltas, logits = self.forward_raw(x)
        return decode_boxes(deltas, self.anchors), torch.sigmoid(logits)
