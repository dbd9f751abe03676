"""FastHand landmark network: 1x3x256x256 crop -> 1x21x64x64 heatmaps.

Architecture (paper, Sec. "Landmark Localization"; the encoder follows MediaPipe Hands):

    stem       3x3 conv stride 2                           256 -> 128
    entry      DownsampleBlock                             128 -> 64
    Low        ResidualBlock x4, DownsampleBlock            64 -> 32
    Middle     encoder: DownStage x2 (downsample + ResidualBlock x4)  32 -> 16 -> 8
               decoder: UpStage x2 (residual blocks + 1x1 conv + resize, + skip)  8 -> 16 -> 32
    High       DownStage x2                                 32 -> 16 -> 8   (encoder output 8x8)
    decoder    3 x (ConvTranspose 4x4 stride 2 + BN + ReLU)  8 -> 16 -> 32 -> 64
    head       1x1 conv to 21 heatmaps                       64x64
    hand heads (optional, hand_heads=True) on the 8x8 encoder output: 1x1 conv to 32
               channels + BN + ReLU, flattened (keeping where things are), a 64-unit
               hidden layer, two logits: presence (a hand is in the crop) and the side
               output: back (the camera sees the back of the hand; with the landmarks'
               layout it gives handedness) or, in networks trained before 2026-12-24,
               handedness (it is a right hand)

Every block is built from depthwise separable convolutions, 1x1 convolutions and skip
connections (models/blocks.py). Downsampling happens early (stem + entry) so the heavy
blocks run at 64x64 and below, which keeps the CPU latency low. With the defaults the
network has 3.16 M parameters (12.8 MB in fp32) and 417 M MACs; most parameters sit in
the cheap 8x8 High blocks and the first deconvolution, while the deconvolutions that
run at 16x16 and 32x32 input are kept narrow (64, 32) because their MACs grow with the
resolution.
"""

from __future__ import annotations

import torch
from torch import nn

from models.blocks import ConvBNReLU, DownsampleBlock, DownStage, ResidualBlock, UpStage
from models.conventions import LANDMARK_OUTPUT, NUM_KEYPOINTS, PRESENCE_OUTPUT, SIDE_OUTPUTS


class DeconvBNReLU(nn.Sequential):
    """ConvTranspose 4x4 stride 2 (doubles H, W) + BatchNorm + ReLU."""

    def __init__(self, in_ch: int, out_ch: int) -> None:
        super().__init__(
            nn.ConvTranspose2d(in_ch, out_ch, 4, stride=2, padding=1, bias=False),
            nn.BatchNorm2d(out_ch),
            nn.ReLU(inplace=True),
        )


class HandHeads(nn.Module):
    """Presence and side logits from the 8x8 encoder output.

    forward(encoded): (B, C, 8, 8) -> (B, 2) float32 logits [presence, side] (the side
    output LandmarkNet.side_output names: back of the hand, or right hand).
    """

    def __init__(self, in_channels: int, reduced: int = 32, hidden: int = 64, grid: int = 8) -> None:
        super().__init__()
        self.reduce = ConvBNReLU(in_channels, reduced, 1)
        self.classify = nn.Sequential(nn.Flatten(), nn.Linear(reduced * grid * grid, hidden),
                                      nn.ReLU(inplace=True), nn.Linear(hidden, 2))

    def forward(self, encoded: torch.Tensor) -> torch.Tensor:
        return self.classify(self.reduce(encoded))


class LandmarkNet(nn.Module):
    """Encoder-decoder heatmap network.

    Constructor keyword arguments (all JSON-serialisable; they are stored as ``arch`` in
    checkpoints):
        stem_channels: width after the stride-2 stem (128x128).
        low_channels: width of the Low part (64x64).
        middle_channels: widths of the Middle part at 32, 16 and 8 pixels.
        high_channels: widths of the High part at 16 and 8 pixels.
        decoder_channels: output widths of the three deconvolutions.
        repeats: residual blocks per stage (the paper's x4).
        up_repeats: residual blocks in each upsampling module.
        kernel: depthwise kernel size.
        num_keypoints: heatmaps produced (21).
        hand_heads: add HandHeads (presence and a side output); ``arch`` names it only when
            True, so the arch of a network without them is what it always was.
        side_output: what the heads' second logit predicts, one of models/conventions.py
            SIDE_OUTPUTS: "back" (the camera sees the back of the hand), or "handedness"
            (a right hand: heads trained before 2026-12-24, whose arch lacks the key).

    Attribute ``arch``: the constructor arguments as a JSON-serialisable dict.

    forward(x): x (B, 3, 256, 256) float32, normalised as models/conventions.py says ->
    (B, num_keypoints, 64, 64) float32 heatmaps. forward_all(x) -> (heatmaps, hand logits
    (B, 2)), for a network with hand heads.
    """

    def __init__(self, stem_channels: int = 24, low_channels: int = 48,
                 middle_channels: tuple[int, int, int] | list[int] = (96, 160, 288),
                 high_channels: tuple[int, int] | list[int] = (224, 448),
                 decoder_channels: tuple[int, int, int] | list[int] = (128, 64, 32),
                 repeats: int = 4, up_repeats: int = 1, kernel: int = 3,
                 num_keypoints: int = NUM_KEYPOINTS, hand_heads: bool = False,
                 side_output: str = "handedness") -> None:
        super().__init__()
        self.arch = {"stem_channels": stem_channels, "low_channels": low_channels,
                     "middle_channels": list(middle_channels), "high_channels": list(high_channels),
                     "decoder_channels": list(decoder_channels), "repeats": repeats,
                     "up_repeats": up_repeats, "kernel": kernel, "num_keypoints": num_keypoints}
        if side_output not in SIDE_OUTPUTS:
            raise ValueError(f"side_output must be one of {SIDE_OUTPUTS}, got {side_output!r}")
        self.side_output = side_output
        if hand_heads:
            self.arch.update(hand_heads=True, side_output=side_output)
        m32, m16, m8 = middle_channels
        h16, h8 = high_channels
        d16, d32, d64 = decoder_channels
        self.stem = ConvBNReLU(3, stem_channels, 3, stride=2)
        self.entry = DownsampleBlock(stem_channels, low_channels, kernel)
        self.low = nn.Sequential(*[ResidualBlock(low_channels, kernel) for _ in range(repeats)],
                                 DownsampleBlock(low_channels, m32, kernel))
        self.middle_down16 = DownStage(m32, m16, repeats, kernel)
        self.middle_down8 = DownStage(m16, m8, repeats, kernel)
        self.middle_up16 = UpStage(m8, m16, up_repeats, kernel)
        self.middle_up32 = UpStage(m16, m32, up_repeats, kernel)
        self.high = nn.Sequential(DownStage(m32, h16, repeats, kernel),
                                  DownStage(h16, h8, repeats, kernel))
        self.decoder = nn.Sequential(DeconvBNReLU(h8, d16), DeconvBNReLU(d16, d32),
                                     DeconvBNReLU(d32, d64))
        self.head = nn.Conv2d(d64, num_keypoints, 1)
        self.hand_heads = HandHeads(h8) if hand_heads else None

    def learn_back(self) -> None:
        """From now on the heads' side logit means "back of the hand" (side_output "back"):
        for training heads whose earlier weights learnt handedness."""
        self.side_output = "back"
        if self.hand_heads is not None:
            self.arch["side_output"] = "back"

    def early_layers(self) -> list[nn.Module]:
        """The high-resolution front that fine-tuning may freeze (training.layer_freezing): the
        stem, the entry block and the low stage, every layer that runs at stride 2 or 4 (about 1%
        of the parameters, a fifth of a --fold-bn training step's time)."""
        return [self.stem, self.entry, self.low]

    def encode(self, x: torch.Tensor) -> torch.Tensor:
        """x (B, 3, 256, 256) -> the encoder output (B, h8, 8, 8)."""
        low = self.low(self.entry(self.stem(x)))          # (B, m32, 32, 32)
        mid16 = self.middle_down16(low)                   # (B, m16, 16, 16)
        mid8 = self.middle_down8(mid16)                   # (B, m8, 8, 8)
        mid = self.middle_up32(self.middle_up16(mid8, mid16), low)  # (B, m32, 32, 32)
        return self.high(mid)                             # (B, h8, 8, 8)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.head(self.decoder(self.encode(x)))    # (B, K, 64, 64)

    def forward_all(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """x -> (heatmaps (B, K, 64, 64), hand logits (B, 2) [presence, right hand])."""
        if self.hand_heads is None:
            raise ValueError("this landmark network has no hand heads (build it with hand_heads=True)")
        encoded = self.encode(x)
        return self.head(self.decoder(encoded)), self.hand_heads(encoded)


class LandmarkOutputs(nn.Module):
    """What a landmarks ONNX file computes: forward(x) -> heatmaps, plus, for a network with
    hand heads, presence (B, 1) and its side output (B, 1) probabilities (sigmoid applied),
    named LANDMARK_OUTPUT, PRESENCE_OUTPUT and network.side_output (models/conventions.py)."""

    def __init__(self, network: LandmarkNet) -> None:
        super().__init__()
        self.network = network
        self.output_names = (LANDMARK_OUTPUT,) + ((PRESENCE_OUTPUT, network.side_output)
                                                  if network.hand_heads is not None else ())

    def forward(self, x: torch.Tensor):
        if self.network.hand_heads is None:
            return self.network(x)
        heatmaps, logits = self.network.forward_all(x)
        probabilities = torch.sigmoid(logits)
        return heatmaps, probabilities[:, 0:1], probabilities[:, 1:2]
