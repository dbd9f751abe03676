"""LandmarkNet: shapes, size budget and structure (paper: 256 in, 8x8 encoder, 21x64x64 out)."""

import torch

from models import LandmarkNet, build_model
from models.complexity import count_macs, count_parameters


def test_output_shape_batch_two():
    net = LandmarkNet().eval()
    with torch.no_grad():
        out = net(torch.rand(2, 3, 256, 256))
    assert out.shape == (2, 21, 64, 64)
    assert out.dtype == torch.float32
    assert torch.isfinite(out).all()


def test_parameters_about_3_2_million_and_at_most_13_mb():
    params = count_parameters(LandmarkNet())
    assert 3.0e6 <= params <= 3.25e6
    assert params * 4 <= 13.0e6


def test_encoder_output_is_8x8_and_decoder_has_three_deconvolutions():
    net = LandmarkNet().eval()
    seen = {}

    def remember(module, inputs, output):
        seen["encoded"] = output.shape

    net.high.register_forward_hook(remember)
    with torch.no_grad():
        net(torch.zeros(1, 3, 256, 256))
    assert seen["encoded"][-2:] == (8, 8)
    deconvs = [m for m in net.decoder.modules() if isinstance(m, torch.nn.ConvTranspose2d)]
    assert len(deconvs) == 3 and all(d.stride == (2, 2) for d in deconvs)


def test_arch_rebuilds_the_same_network():
    net = LandmarkNet(high_channels=(192, 320))
    twin = build_model("landmarks", **net.arch)
    assert count_parameters(twin) == count_parameters(net)
    assert twin.arch == net.arch


def test_mac_count_within_cpu_budget():
    macs = count_macs(LandmarkNet().eval(), torch.zeros(1, 3, 256, 256))
    assert 2e8 < macs < 6e8
