"""Fine-tuning with the networks' high-resolution front frozen (``--freeze-early``).

The first layers of both networks run at strides 2 and 4, on the largest feature maps: they
hold about 1% of the parameters but a large share of a training step, above all of its
backward pass. Their features (edges, colour, texture) are the most generic a network learns,
and fine-tuning from trained weights barely moves them. Frozen, they get no gradients, and as
the input image needs none either, autograd records nothing for them: the backward pass ends
where the trainable layers begin. Their BatchNorms stay in eval mode (running statistics
used, not updated) whatever mode the rest of the network is in.

    frozen = freeze_early_layers(model)    # in place; number of parameters frozen

Each network says which layers form its front (``early_layers()``, models/detector.py and
models/landmark_net.py). Weights files are unchanged: the frozen layers keep their values.
"""

from __future__ import annotations

from torch import nn


def _hold_eval_mode(module: nn.Module, _inputs) -> None:
    """Forward pre-hook: the frozen module and its children run in eval mode."""
    if module.training:
        module.eval()


def freeze_early_layers(model: nn.Module) -> int:
    """Freeze ``model.early_layers()`` in place: no gradients for their parameters, eval mode
    for their BatchNorms on every forward pass. Returns the number of parameters frozen."""
    frozen = 0
    for layer in model.early_layers():
        for parameter in layer.parameters():
            parameter.requires_grad_(False)
            frozen += parameter.numel()
        layer.eval()
        layer.register_forward_pre_hook(_hold_eval_mode)
    return frozen
