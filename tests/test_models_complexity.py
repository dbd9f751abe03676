"""MAC counter: known values for single layers."""

import torch
from torch import nn

from models.complexity import count_macs, count_parameters


def test_conv_depthwise_deconv_linear_macs():
    x = torch.zeros(1, 8, 16, 16)
    assert count_macs(nn.Conv2d(8, 4, 3, padding=1), x) == 16 * 16 * 4 * 8 * 9
    assert count_macs(nn.Conv2d(8, 8, 3, padding=1, groups=8), x) == 16 * 16 * 8 * 9
    assert count_macs(nn.ConvTranspose2d(8, 4, 4, stride=2, padding=1), x) == 16 * 16 * 8 * 4 * 16
    assert count_macs(nn.Linear(10, 3), torch.zeros(2, 10)) == 2 * 3 * 10


def test_parameter_count():
    assert count_parameters(nn.Conv2d(8, 4, 3)) == 8 * 4 * 9 + 4
