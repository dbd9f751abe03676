"""Landmark augmentation for gesture training: copies of the training hands turned in the
image, stretched, and with point noise, their features made again by
runtime/gesture_features.py.

    more = augmented(examples.subset(examples.split == "train"), AugmentSettings(copies=4), seed=0)

A turn changes only the direction values of the features (the rest is normalised for
rotation), so it teaches the classifier which directions a gesture allows; for the
command set the label of a copy is the command rule's on the teacher's hand turned and
stretched the same way (GestureExamples.label_points), so a thumbs up turned upside down
becomes a thumbs down and a pointing up turned sideways "none"; copies the rule cannot
call are dropped (the rule does not depend on handedness: it measures lengths, and
sides relative to the hand's own). For the sets labelled by file the label stays, so their turns are kept
small (settings.rotation).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from runtime.gesture_features import hand_features
from training.gestures.command_rule import COMMANDS, command_label
from training.gestures.label_sets import GestureExamples


@dataclass(frozen=True)
class AugmentSettings:
    """copies: augmented copies per hand (0: none); rotation: largest in-plane turn,
    degrees, either way (uniform), for sets labelled by file; rule_rotation: the same for
    the command set, whose labels follow the turn; stretch: x and y are scaled by
    independent factors in 1 +- stretch (aspect and foreshortening); point_noise: std of the
    Gaussian added to each point, as a share of the hand's landmark box; mixed: hands
    made by swapping fingers (finger_mix.py), per pipeline, added before the copies are
    made (command set only); upside_down: copies of each thumbs up turned by 180 degrees
    (+- rule_rotation), which the rule calls thumbs down (command set only: the sources
    hold almost no thumbs down)."""

    copies: int = 0
    mixed: int = 0
    upside_down: int = 0
    rotation: float = 20.0
    rule_rotation: float = 180.0
    stretch: float = 0.1
    point_noise: float = 0.01


def transform(points: np.ndarray, angle: float, scale: np.ndarray) -> np.ndarray:
    """(21, 2) points turned by angle (radians) about the wrist, then scaled per axis by
    scale (2,) about the wrist, in frame pixels."""
    cos, sin = np.cos(angle), np.sin(angle)
    centred = points - points[0]
    return (centred @ np.array([[cos, -sin], [sin, cos]]).T) * scale + points[0]


def augmented(examples: GestureExamples, settings: AugmentSettings, seed: int, turn: float = 0.0) -> GestureExamples:
    """settings.copies augmented copies of every row of examples (rows the command rule
    cannot call after the change left out), with their features and labels made again and
    their label_points turned and stretched with them (so that a copy can be copied again,
    as the upside-down thumbs are); turn (radians) is added to every copy's random turn."""
    generator = np.random.default_rng(seed)
    by_rule = examples.gesture_set == "commands"
    limit = np.radians(settings.rule_rotation if by_rule else settings.rotation)
    keep, features, labels, landmarks, label_points = [], [], [], [], []
    for _ in range(settings.copies):
        for index in range(len(examples.labels)):
            angle = turn + generator.uniform(-limit, limit)
            scale = 1.0 + generator.uniform(-settings.stretch, settings.stretch, 2)
            points = transform(examples.landmarks[index].astype(np.float64), angle, scale)
            size = float(np.ptp(points, axis=0).max())
            points += generator.normal(0.0, settings.point_noise * size, points.shape)
            turned = transform(examples.label_points[index].astype(np.float64), angle, scale)
            label = int(examples.labels[index])
            if by_rule:
                name = command_label(turned, None)
                if name is None:
                    continue
                label = COMMANDS.index(name)
            keep.append(index)
            features.append(hand_features(points, examples.handedness[index] or None))
            labels.append(label)
            landmarks.append(points)
            label_points.append(turned)
    return examples.remade(keep, features, labels, landmarks, label_points)


def upside_down(examples: GestureExamples, settings: AugmentSettings, seed: int) -> GestureExamples:
    """settings.upside_down copies of each thumbs up of the command examples, turned by
    180 degrees (augmented, turn=pi): a proper turn, so the hand's side stays and only the
    direction values of the features change; the rule relabels them (thumbs down)."""
    thumbs = examples.subset(examples.labels == COMMANDS.index("thumbs up"))
    return augmented(thumbs, replace(settings, copies=settings.upside_down), seed, turn=np.pi)
