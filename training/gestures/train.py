"""Training one gesture set's classifier on the training split of its examples
(label_sets.py: both pipelines' hands, with augmented copies: augment.py), reproducibly on
the CPU (fixed seed, one thread).

    model = train_gestures(build_examples("digits", cache_dir), TrainSettings())
    model.save("runtime/gesture_models/digits.npz")
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import nn

from runtime.gesture_model import GestureModel
from training.gestures.augment import AugmentSettings, augmented, upside_down
from training.gestures.finger_mix import mixed_hands
from training.gestures.label_sets import GestureExamples, joined
from training.gestures.model import GestureMLP, to_gesture_model


@dataclass(frozen=True)
class TrainSettings:
    """epochs over the training rows in batches of batch_size, AdamW at lr with
    weight_decay, label_smoothing; noise: std of the Gaussian added to the landmark
    features each step (palm units; the direction values get none); hidden: MLP sizes;
    class_balance: each class's loss is weighted by (mean class count / its count) to this
    power (0: unweighted, 1: every class weighs alike); augment: the copies added to the
    training rows; seed: weights, order, noise and copies."""

    epochs: int = 200
    batch_size: int = 128
    lr: float = 3e-3
    weight_decay: float = 1e-4
    label_smoothing: float = 0.05
    noise: float = 0.03
    hidden: tuple[int, ...] = (64, 64)
    class_balance: float = 0.0
    augment: AugmentSettings = AugmentSettings()
    seed: int = 0


SET_SETTINGS = {"commands": TrainSettings(epochs=100, augment=AugmentSettings(copies=1, mixed=20000,
                                                                            rule_rotation=180.0, upside_down=4,
                                                                            point_noise=0.03))}
"""Each set's training settings where they differ from TrainSettings(): chosen on the
validation split (docs/gestures.md, "Choosing the command training")."""


def set_settings(gesture_set: str) -> TrainSettings:
    """The training settings of one gesture set (SET_SETTINGS, else the defaults)."""
    return SET_SETTINGS.get(gesture_set, TrainSettings())


def class_weights(labels: np.ndarray, classes: int, power: float) -> torch.Tensor:
    """(classes,) float32 loss weights (mean count / count) ** power of the classes
    present in labels (N,) int; 1 for absent classes (they give no loss anyway)."""
    counts = np.bincount(labels, minlength=classes).astype(np.float64)
    present = counts > 0
    weights = np.ones(classes)
    weights[present] = (counts[present].mean() / counts[present]) ** power
    return torch.from_numpy(weights.astype(np.float32))


def train_gestures(examples: GestureExamples, settings: TrainSettings) -> GestureModel:
    """A GestureModel trained on the rows of examples whose split is "train"."""
    torch.manual_seed(settings.seed)
    torch.set_num_threads(1)
    train = examples.subset(examples.split == "train")
    counts = {str(pipeline): int((train.pipeline == pipeline).sum()) for pipeline in np.unique(train.pipeline)}
    groups = int(len(np.unique(train.group)))
    made = {"mixed_hands": 0, "upside_down": 0, "augmented_copies": 0}
    if settings.augment.mixed and examples.gesture_set == "commands":
        mixed = mixed_hands(train, settings.augment.mixed, settings.seed)
        train, made["mixed_hands"] = joined(train, mixed), len(mixed.labels)
    if settings.augment.upside_down and examples.gesture_set == "commands":
        turned = upside_down(train, settings.augment, settings.seed)
        train, made["upside_down"] = joined(train, turned), len(turned.labels)
    if settings.augment.copies:
        copies = augmented(train, settings.augment, settings.seed)
        train, made["augmented_copies"] = joined(train, copies), len(copies.labels)
    features, labels = torch.from_numpy(train.features), torch.from_numpy(train.labels)
    net = GestureMLP(len(examples.classes), settings.hidden)
    optimiser = torch.optim.AdamW(net.parameters(), lr=settings.lr, weight_decay=settings.weight_decay)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, settings.epochs)
    loss_of = nn.CrossEntropyLoss(weight=class_weights(train.labels, len(examples.classes), settings.class_balance),
                                  label_smoothing=settings.label_smoothing)
    noise_scale = torch.ones(features.shape[1])
    noise_scale[-2:] = 0.0
    generator = torch.Generator().manual_seed(settings.seed)
    for _ in range(settings.epochs):
        for batch in torch.randperm(len(labels), generator=generator).split(settings.batch_size):
            noise = torch.randn(len(batch), features.shape[1], generator=generator) * settings.noise * noise_scale
            loss = loss_of(net(features[batch] + noise), labels[batch])
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
        schedule.step()
    net.eval()
    info = {"settings": asdict(settings), "train_hands": counts, "train_groups": groups, **made}
    return to_gesture_model(net, examples.classes, examples.gesture_set, info)
