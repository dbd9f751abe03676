"""SSD anchors of the 192x192 palm detector (MediaPipe's palm anchor scheme).

Four layers with strides 8, 16, 16, 16 and two anchors per layer; consecutive layers of
the same stride share one grid, so the 8-stride grid (24x24) has 2 anchors per cell and
the 16-stride grid (12x12) has 6: 24*24*2 + 12*12*6 = 2016 anchors. Every anchor has a
fixed size of 1 (the regressors are in input pixels), so only centres are stored.
"""

from __future__ import annotations

import numpy as np

PALM_INPUT_SIZE = 192
PALM_STRIDES = (8, 16, 16, 16)
ANCHORS_PER_LAYER = 2
ANCHOR_OFFSET = 0.5


def palm_anchors(input_size: int = PALM_INPUT_SIZE, strides=PALM_STRIDES,
                 anchors_per_layer: int = ANCHORS_PER_LAYER) -> np.ndarray:
    """Anchor centres, (N, 2) float32 [x, y] normalised to [0, 1], in the model's output order.

    Order: grid by grid (layers of equal stride merged), row by row, column by column,
    then the anchors of one cell.
    """
    groups: list[tuple[int, int]] = []
    for stride in strides:
        if groups and groups[-1][0] == stride:
            groups[-1] = (stride, groups[-1][1] + anchors_per_layer)
        else:
            groups.append((stride, anchors_per_layer))
    centres = []
    for stride, per_cell in groups:
        cells = int(np.ceil(input_size / stride))
        grid = (np.arange(cells, dtype=np.float64) + ANCHOR_OFFSET) / cells
        ys, xs = np.meshgrid(grid, grid, indexing="ij")
        cell_centres = np.stack([xs.ravel(), ys.ravel()], axis=1)
        centres.append(np.repeat(cell_centres, per_cell, axis=0))
    return np.concatenate(centres).astype(np.float32)
