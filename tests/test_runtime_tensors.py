"""Input tensors: channel order and per-channel normalisation from the metadata."""

import numpy as np
import pytest

from runtime.model_info import ModelInfo
from runtime.tensors import TensorMaker


def info(color_order, mean, std, size=(4, 3)):
    return ModelInfo(path="m.onnx", kind="landmarks", version="0", input_name="image", input_size=size,
                     layout="NCHW", color_order=color_order, mean=mean, std=std, output_layout={})


@pytest.mark.parametrize("color_order", ["RGB", "BGR"])
def test_channels_and_normalisation(color_order):
    image = np.zeros((3, 4, 3), np.uint8)
    image[..., 0], image[..., 1], image[..., 2] = 10, 100, 200  # B, G, R
    tensor = TensorMaker(info(color_order, (1.0, 2.0, 3.0), (2.0, 4.0, 8.0)))(image)
    assert tensor.shape == (1, 3, 3, 4) and tensor.dtype == np.float32
    first, second, third = (200, 100, 10) if color_order == "RGB" else (10, 100, 200)
    assert np.allclose(tensor[0, 0], (first - 1) / 2) and np.allclose(tensor[0, 1], (second - 2) / 4)
    assert np.allclose(tensor[0, 2], (third - 3) / 8)


def test_wrong_size_is_refused():
    with pytest.raises(ValueError, match="the model takes 4x3"):
        TensorMaker(info("RGB", (0, 0, 0), (1, 1, 1)))(np.zeros((5, 5, 3), np.uint8))
