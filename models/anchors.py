"""SSD anchors of the hand detector and the box encoding between boxes and anchors.

Coordinates are normalised to the detector input: 0 is the left (top) edge of the
256x256 input and 1 its right (bottom) edge, so a normalised x maps to the pixel-centre
coordinate of runtime/crop_framing.py as ``x * 256 - 0.5``.

Anchors are (cx, cy, w, h). For a feature map of H x W cells with stride s, the
anchors of cell (i, j) are centred at ((j + 0.5) * s, (i + 0.5) * s) / input_size, and
the anchor order is level by level, then row i, column j, then anchor shape: the same
order as the flattened head outputs (B, H, W, A, ...).

Encoding (SSD, with variances v = (0.1, 0.1, 0.2, 0.2)):
    dx = (bx - ax) / (aw * v0)      dy = (by - ay) / (ah * v1)
    dw = log(bw / aw) / v2          dh = log(bh / ah) / v3
Decoding is the inverse, with the log-size deltas clamped (see MAX_LOG_SCALE) and the
corners clipped to [0, 1].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from models.conventions import BOX_VARIANCES

MAX_LOG_SCALE = math.log(1000.0 / 16.0)
"""Upper bound of dw * v2 and dh * v3 before exp() in decoding (keeps exp finite)."""


@dataclass(frozen=True)
class AnchorLevel:
    """Anchors of one feature map: its stride (input pixels) and its anchor shapes.

    shapes: (width, height) pairs in input pixels, one anchor per shape and cell.
    """

    stride: int
    shapes: tuple[tuple[float, float], ...]


def level_shapes(small: float, large: float, ratios: tuple[float, ...]) -> tuple[tuple[float, float], ...]:
    """Anchor shapes of one level: ``small`` at each aspect ratio (w / h), plus ``large`` square.

    Returns (w, h) pairs in pixels; the area of each ``small`` shape is small**2.
    """
    shapes = [(small * math.sqrt(r), small / math.sqrt(r)) for r in ratios]
    shapes.append((large, large))
    return tuple(shapes)


def default_levels(input_size: int, strides: tuple[int, ...], min_size: float,
                   ratios: tuple[float, ...]) -> tuple[AnchorLevel, ...]:
    """Anchor levels with sizes in a geometric progression from ``min_size`` to ``input_size``.

    Each level gets two sizes (small with every ratio, large square), so level k covers
    sizes[2k] and sizes[2k + 1] of a progression of 2 * len(strides) sizes.
    """
    count = 2 * len(strides)
    step = (input_size / min_size) ** (1.0 / (count - 1))
    sizes = [min_size * step ** i for i in range(count)]
    return tuple(AnchorLevel(s, level_shapes(sizes[2 * k], sizes[2 * k + 1], ratios))
                 for k, s in enumerate(strides))


def make_anchors(levels: tuple[AnchorLevel, ...], input_size: int) -> torch.Tensor:
    """All anchors as a float32 (N, 4) tensor of normalised (cx, cy, w, h), in head order."""
    rows = []
    for level in levels:
        cells = input_size // level.stride
        centres = (torch.arange(cells, dtype=torch.float64) + 0.5) * level.stride / input_size
        cy, cx = torch.meshgrid(centres, centres, indexing="ij")
        shapes = torch.tensor(level.shapes, dtype=torch.float64) / input_size   # (A, 2)
        a = len(level.shapes)
        grid = torch.stack([cx, cy], dim=-1).reshape(-1, 1, 2).expand(-1, a, 2)
        sizes = shapes.reshape(1, a, 2).expand(grid.shape[0], a, 2)
        rows.append(torch.cat([grid, sizes], dim=-1).reshape(-1, 4))
    return torch.cat(rows).to(torch.float32)


def encode_boxes(boxes: torch.Tensor, anchors: torch.Tensor,
                 variances: tuple[float, float, float, float] = BOX_VARIANCES) -> torch.Tensor:
    """SSD regression targets of boxes relative to anchors.

    boxes: (..., N, 4) normalised x1, y1, x2, y2 (x2 > x1, y2 > y1); anchors: (N, 4)
    normalised cx, cy, w, h. Returns deltas (..., N, 4) float: dx, dy, dw, dh.
    """
    bw = boxes[..., 2] - boxes[..., 0]
    bh = boxes[..., 3] - boxes[..., 1]
    bx = boxes[..., 0] + 0.5 * bw
    by = boxes[..., 1] + 0.5 * bh
    ax, ay, aw, ah = anchors.unbind(-1)
    return torch.stack([
        (bx - ax) / (aw * variances[0]),
        (by - ay) / (ah * variances[1]),
        torch.log(bw / aw) / variances[2],
        torch.log(bh / ah) / variances[3],
    ], dim=-1)


def decode_boxes(deltas: torch.Tensor, anchors: torch.Tensor,
                 variances: tuple[float, float, float, float] = BOX_VARIANCES) -> torch.Tensor:
    """Inverse of encode_boxes: deltas (..., N, 4) + anchors (N, 4) -> boxes (..., N, 4).

    Boxes are normalised x1, y1, x2, y2 clipped to [0, 1]; the log-size deltas are
    clamped to MAX_LOG_SCALE before exp(). This is the decoding inside the ONNX graph.
    """
    ax, ay, aw, ah = anchors.unbind(-1)
    cx = ax + deltas[..., 0] * variances[0] * aw
    cy = ay + deltas[..., 1] * variances[1] * ah
    half_w = 0.5 * aw * torch.exp(torch.clamp(deltas[..., 2] * variances[2], max=MAX_LOG_SCALE))
    half_h = 0.5 * ah * torch.exp(torch.clamp(deltas[..., 3] * variances[3], max=MAX_LOG_SCALE))
    boxes = torch.stack([cx - half_w, cy - half_h, cx + half_w, cy + half_h], dim=-1)
    return torch.clamp(boxes, 0.0, 1.0)
