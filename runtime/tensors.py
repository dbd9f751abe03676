"""Turning an image into the network input tensor the metadata describes."""

from __future__ import annotations

import numpy as np

from runtime.model_info import ModelInfo


class TensorMaker:
    """Converts HxWx3 uint8 BGR images to 1x3xHxW float32 tensors, normalised per channel.

    Channels are put in the model's ``color_order`` and mapped to
    ``(pixel - mean) / std``. The output buffer is reused between calls (copy the
    result if you keep it past the next call).
    """

    def __init__(self, info: ModelInfo) -> None:
        std = np.asarray(info.std, dtype=np.float32)
        self._scale = (1.0 / std)[:, None, None]
        self._bias = (-np.asarray(info.mean, dtype=np.float32) / std)[:, None, None]
        self._reverse = info.color_order == "RGB"
        width, height = info.input_size
        self._out = np.empty((1, 3, height, width), dtype=np.float32)

    def __call__(self, image: np.ndarray) -> np.ndarray:
        """image: HxWx3 uint8 BGR of the model's input size -> (1, 3, H, W) float32."""
        if image.shape[:2] != self._out.shape[2:]:
            raise ValueError(f"image is {image.shape[1]}x{image.shape[0]}, the model takes "
                             f"{self._out.shape[3]}x{self._out.shape[2]}")
        chw = image.transpose(2, 0, 1)
        if self._reverse:
            chw = chw[::-1]
        planes = self._out[0]
        np.copyto(planes, chw, casting="unsafe")
        planes *= self._scale
        planes += self._bias
        return self._out
