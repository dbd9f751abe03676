"""models/equivalent_forms.py: the rewritten forms compute what the originals compute."""

import numpy as np
import pytest
import torch
from torch import nn

from models import conventions
from models.equivalent_forms import RawImageInput, SubPixelDeconv, with_subpixel_decoder
from models.landmark_net import LandmarkNet


@pytest.mark.parametrize("bias", [False, True])
def test_subpixel_deconv_equals_the_transposed_convolution(bias):
    torch.manual_seed(0)
    deconv = nn.ConvTranspose2d(5, 3, 4, stride=2, padding=1, bias=bias)
    x = torch.randn(2, 5, 6, 7)
    with torch.no_grad():
        expected, got = deconv(x), SubPixelDeconv(deconv)(x)
    assert got.shape == expected.shape == (2, 3, 12, 14)
    assert torch.allclose(got, expected, atol=1e-5)


def test_subpixel_deconv_refuses_other_transposed_convolutions():
    with pytest.raises(ValueError, match="stride 2, padding 1"):
        SubPixelDeconv(nn.ConvTranspose2d(4, 4, 3, stride=2, padding=1))


def test_landmark_net_with_subpixel_decoder_keeps_its_outputs():
    torch.manual_seed(1)
    network = LandmarkNet(decoder_channels=(16, 8, 8)).eval()
    rewritten = with_subpixel_decoder(network).eval()
    assert not any(isinstance(m, nn.ConvTranspose2d) for m in rewritten.modules())
    assert any(isinstance(m, nn.ConvTranspose2d) for m in network.modules())
    x = torch.randn(1, 3, 256, 256)
    with torch.no_grad():
        assert torch.allclose(rewritten(x), network(x), atol=1e-5)


def test_raw_image_input_normalises_like_the_contract():
    wrapped = RawImageInput(nn.Identity()).eval()
    image = np.random.default_rng(0).integers(0, 256, (1, 4, 5, 3), dtype=np.uint8)
    seen = wrapped(torch.from_numpy(image))
    planes = image[0].transpose(2, 0, 1).astype(np.float32)
    if conventions.COLOR_ORDER == "RGB":
        planes = planes[::-1]
    mean = np.asarray(conventions.PIXEL_MEAN, np.float32)[:, None, None]
    std = np.asarray(conventions.PIXEL_STD, np.float32)[:, None, None]
    np.testing.assert_allclose(seen[0].numpy(), (planes - mean) / std, rtol=1e-6, atol=1e-6)
    assert wrapped.example.dtype == torch.uint8 and tuple(wrapped.example.shape) == (1, 256, 256, 3)
