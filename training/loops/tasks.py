"""The two training tasks: what the network is, how a batch becomes a loss, how a
validation pass becomes a metric.

Both tasks take batches of uint8 RGB images (B, 3, 256, 256), normalise them as
models/conventions.py says ((pixel - mean) / std) and feed the network in channels_last
when asked. ``train_module`` is what the optimiser steps through (and what DDP wraps);
``model`` is the plain network that checkpoints and shipped weights hold.
"""

from __future__ import annotations

import functools
import math
import sys
import warnings
from contextlib import nullcontext

import numpy as np
import torch
from torch import nn
from torch.utils.data import Dataset
from tqdm import tqdm

from models.conventions import HEATMAP_SIZE, INPUT_SIZE, PIXEL_MEAN, PIXEL_STD
from models.detector import decode_boxes, encode_boxes
from models.registry import build_model
from runtime.detector import decode_detections
from runtime.crop_framing import apply_affine, heatmap_to_crop
from runtime.hand_side import right_from_back
from runtime.heatmaps import decode_heatmaps
from runtime.letterbox import fit_letterbox
from training import metrics
from training.anchors_match import match_batch
from training.train_config import ConfigError, TrainConfig
from training.loops.examples import DetectorExamples, LandmarkExamples, collate_detector
from training.losses import (box_regression_loss, focal_loss, hard_negative_mining_loss,
                             heatmap_mse)
from training.targets import gaussian_heatmaps, keypoint_weights

VAL_SCORE_THRESHOLD = 0.01
"""Detections scoring below this are not ranked for AP@0.5."""
VAL_NMS_IOU = 0.45
VAL_MAX_DETECTIONS = 100


def to_input(images: torch.Tensor, device: torch.device, channels_last: bool) -> torch.Tensor:
    """(B, 3, H, W) uint8 RGB -> normalised float32 network input on ``device``."""
    x = images.to(device, non_blocking=True).float()
    mean = torch.tensor(PIXEL_MEAN, device=device).view(1, 3, 1, 1)
    std = torch.tensor(PIXEL_STD, device=device).view(1, 3, 1, 1)
    x = (x - mean) / std
    return x.contiguous(memory_format=torch.channels_last) if channels_last else x


BF16_CPU_FLAGS = ("amx_bf16", "avx512_bf16")
"""/proc/cpuinfo flags of CPUs with bfloat16 instructions; elsewhere bfloat16 autocast is
emulated (about 25x slower than float32 for the landmark net on an AMD EPYC without them)."""


@functools.cache
def cpu_has_bf16() -> bool:
    """Whether this CPU has bfloat16 instructions (Linux /proc/cpuinfo flags; False where unknown)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as file:
            flags = {flag for line in file if line.startswith("flags") for flag in line.split(":", 1)[1].split()}
    except OSError:
        return False
    return any(flag in flags for flag in BF16_CPU_FLAGS)


def autocast(device: torch.device, config: TrainConfig):
    """bfloat16 autocast on CUDA when config.amp, on CPU when config.cpu_amp and the CPU has
    bfloat16 instructions (else float32, with a warning once); else a no-op context."""
    if config.amp and device.type == "cuda":
        return torch.autocast(device.type, dtype=torch.bfloat16)
    if config.cpu_amp and device.type == "cpu":
        if cpu_has_bf16():
            return torch.autocast(device.type, dtype=torch.bfloat16)
        warn_no_bf16()
    return nullcontext()


@functools.cache
def warn_no_bf16() -> None:
    """Say once that --cpu-amp is ignored on this CPU."""
    warnings.warn(f"--cpu-amp ignored: this CPU has no bfloat16 instructions ({' or '.join(BF16_CPU_FLAGS)}), "
                  "where bfloat16 autocast is many times slower than float32; training in float32",
                  RuntimeWarning, stacklevel=3)


def progress(loader, config: TrainConfig):
    """The validation loader wrapped in a transient tqdm bar (when progress bars are on)."""
    return tqdm(loader, desc="validate", leave=False, disable=not config.progress, file=sys.stderr,
                dynamic_ncols=True)


class RawDetector(nn.Module):
    """Wraps a DetectorNet so that forward() returns forward_raw() (deltas, logits):
    DDP synchronises gradients only through forward()."""

    def __init__(self, detector: nn.Module) -> None:
        super().__init__()
        self.detector = detector

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.detector.forward_raw(x)


class AllLandmarkOutputs(nn.Module):
    """Wraps a LandmarkNet with hand heads so that forward() returns forward_all() (heatmaps,
    hand logits): DDP synchronises gradients only through forward()."""

    def __init__(self, network: nn.Module) -> None:
        super().__init__()
        self.network = network

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.network.forward_all(x)


class LandmarkTask:
    """Heatmap regression of the 21 landmarks; validation metric PCK@pck_threshold of the
    ground-truth box size, measured in source-image pixels with the runtime's decoder.

    A network with hand heads (and hand_heads_weight > 0) trains them with the trunk: binary
    cross-entropy of presence on every crop (negative_share of them show no hand, and train
    no heatmap) and of the back of the hand (side_output "back", which these heads learn
    from now on: LandmarkNet.learn_back) on the crops of a hand whose side is known."""

    name = "landmarks"
    metric_name = "PCK@0.2"

    def __init__(self, config: TrainConfig, device: torch.device) -> None:
        self.config, self.device = config, device
        self.metric_name = f"PCK@{config.pck_threshold:g}"
        self.model = build_model("landmarks", **config.arch)
        self.train_heads = self.model.hand_heads is not None and config.hand_heads_weight > 0
        if config.negative_share > 0 and not self.train_heads:
            raise ConfigError("--negative-share needs hand heads that train: a network with "
                              "--arch '{\"hand_heads\": true}' (or --init-weights that have them) "
                              "and --hand-heads-weight > 0")
        if self.train_heads:
            self.model.learn_back()
        self.train_module = AllLandmarkOutputs(self.model) if self.train_heads else self.model
        self.collate = None

    def train_dataset(self, source) -> Dataset:
        return LandmarkExamples(source, self.config.seed, self.config.crop_augment, self.config.negative_share)

    def val_dataset(self, source) -> Dataset:
        return LandmarkExamples(source, self.config.seed, None)

    def _predict_and_loss(self, module: nn.Module, batch: dict, training: bool):
        """(float32 heatmaps (B, 21, 64, 64), hand logits (B, 2) or None, loss); bfloat16
        autocast only when ``training``. module is train_module or the plain network."""
        x = to_input(batch["image"], self.device, self.config.channels_last)
        logits = None
        with autocast(self.device, self.config) if training else nullcontext():
            if self.train_heads:
                pred, logits = module(x) if module is self.train_module else module.forward_all(x)
                logits = logits.float()
            else:
                pred = module(x)
            pred = pred.float()
        keypoints = batch["keypoints"].to(self.device)
        presence = batch["presence"].to(self.device)
        target = gaussian_heatmaps(keypoints, pred.shape[-1], self.config.heatmap_sigma)
        weights = keypoint_weights(batch["visible"].to(self.device), self.config.invisible_weight) * presence[:, None]
        loss = heatmap_mse(pred, target, weights, self.config.heatmap_foreground_weight)
        if logits is not None:
            back = batch["back"].to(self.device)
            loss = loss + self.config.hand_heads_weight * hand_heads_loss(logits, presence, back)
        return pred, logits, loss

    def loss(self, batch: dict) -> torch.Tensor:
        """Scalar training loss of one batch (through train_module)."""
        return self._predict_and_loss(self.train_module, batch, training=True)[2]

    @torch.no_grad()
    def validate(self, loader) -> dict:
        """{"val_loss", "val_metric", "epe_px", "auc"} over the validation loader (eval mode),
        and "handedness_agreement" (share of hands of known side whose side the heads' back
        output and the predicted landmarks give, as the runtime derives it) when the hand
        heads train."""
        self.model.eval()
        losses, preds, gts, visible, boxes, sides, known_right = [], [], [], [], [], [], []
        for batch in progress(loader, self.config):
            pred, logits, loss = self._predict_and_loss(self.model, batch, training=False)
            losses.append(float(loss) * len(pred))
            heatmaps = pred.cpu().numpy()
            for i in range(len(heatmaps)):
                peaks = decode_heatmaps(heatmaps[i])[:, :2]
                crop_points = heatmap_to_crop(peaks, INPUT_SIZE, HEATMAP_SIZE)
                preds.append(apply_affine(batch["crop_to_frame"][i].numpy(), crop_points))
                if logits is not None and batch["right"][i] >= 0:
                    back = float(torch.sigmoid(logits[i, 1]))
                    sides.append(right_from_back(crop_points, back) >= 0.5)
                    known_right.append(bool(batch["right"][i] == 1))
            gts.append(batch["frame_keypoints"].numpy())
            visible.append(batch["visible"].numpy())
            boxes.append(batch["box"].numpy())
        self.model.train()
        pred_xy, gt_xy = np.stack(preds), np.concatenate(gts)
        vis, box = np.concatenate(visible), np.concatenate(boxes)
        figures = {"val_loss": sum(losses) / len(pred_xy),
                   "val_metric": metrics.box_pck(pred_xy, gt_xy, vis, box, self.config.pck_threshold),
                   "epe_px": metrics.epe_px(pred_xy, gt_xy, vis),
                   "auc": metrics.pck_auc(pred_xy, gt_xy, vis)}
        if sides:
            figures["handedness_agreement"] = float((np.array(sides) == np.array(known_right)).mean())
        return figures


def hand_heads_loss(logits: torch.Tensor, presence: torch.Tensor, side: torch.Tensor) -> torch.Tensor:
    """Presence binary cross-entropy on every crop plus side binary cross-entropy on the
    crops of a hand of known side. logits (B, 2) float [presence, side]; presence (B,) float
    0 / 1; side (B,) int64 labels of the side output (back: 1 back, 0 palm), -1 unknown or no
    hand. Returns a scalar."""
    loss = nn.functional.binary_cross_entropy_with_logits(logits[:, 0], presence)
    known = side >= 0
    if known.any():
        loss = loss + nn.functional.binary_cross_entropy_with_logits(logits[known, 1], side[known].float())
    return loss


class DetectorTask:
    """SSD training of the hand detector; validation metric AP@0.5 in frame pixels after
    the runtime's own post-processing (runtime.detector.decode_detections: NMS)."""

    name = "detector"
    metric_name = "AP@0.5"

    def __init__(self, config: TrainConfig, device: torch.device) -> None:
        self.config, self.device = config, device
        self.model = build_model("detector", **config.arch)
        self.train_module = RawDetector(self.model)
        self.collate = collate_detector

    def train_dataset(self, source) -> Dataset:
        return DetectorExamples(source, self.config.seed, self.config.frame_augment)

    def val_dataset(self, source) -> Dataset:
        return DetectorExamples(source, self.config.seed, None)

    def _outputs_and_loss(self, module: nn.Module, batch: dict, training: bool):
        """(float32 deltas (B, N, 4), logits (B, N), loss); bfloat16 autocast only when ``training``."""
        c = self.config
        x = to_input(batch["image"], self.device, c.channels_last)
        with autocast(self.device, c) if training else nullcontext():
            deltas, logits = (out.float() for out in module(x))
        anchors = self.model.anchors
        positive, target_deltas, ignored = match_batch(batch["boxes"], anchors, encode_boxes,
                                                       c.iou_positive, batch.get("ignore"), c.positive_top_k)
        if c.cls_loss == "focal":
            cls = focal_loss(logits, positive, c.focal_gamma, c.focal_alpha, ignored)
        else:
            cls = hard_negative_mining_loss(logits, positive, c.neg_pos_ratio, ignored)
        box = box_regression_loss(deltas, target_deltas, positive)
        return deltas, logits, cls + c.box_weight * box

    def loss(self, batch: dict) -> torch.Tensor:
        """Scalar training loss of one batch (classification + box_weight * box)."""
        return self._outputs_and_loss(self.train_module, batch, training=True)[2]

    @torch.no_grad()
    def validate(self, loader) -> dict:
        """{"val_loss", "val_metric" (AP@0.5), "recall@0.5"} over the validation loader."""
        self.model.eval()
        raw = RawDetector(self.model)
        losses, detections, truths, count = [], [], [], 0
        for batch in progress(loader, self.config):
            deltas, logits, loss = self._outputs_and_loss(raw, batch, training=False)
            losses.append(float(loss) * len(deltas))
            count += len(deltas)
            boxes = decode_boxes(deltas, self.model.anchors).cpu().numpy()
            scores = torch.sigmoid(logits).cpu().numpy()
            for i in range(len(boxes)):
                width, height = (int(v) for v in batch["frame_size"][i])
                letterbox = fit_letterbox(width, height, INPUT_SIZE, INPUT_SIZE)
                found = decode_detections(boxes[i], scores[i], letterbox, VAL_SCORE_THRESHOLD,
                                          VAL_NMS_IOU, VAL_MAX_DETECTIONS)
                detections.append(np.array([[*d.box, d.score] for d in found]).reshape(-1, 5))
                truths.append(batch["frame_boxes"][i].numpy())
        self.model.train()
        ap = metrics.average_precision(detections, truths, 0.5)
        return {"val_loss": sum(losses) / count,
                "val_metric": ap if math.isfinite(ap) else float("nan"),
                "recall@0.5": metrics.recall_at(detections, truths, 0.5)}


def make_task(config: TrainConfig, device: torch.device):
    """The LandmarkTask or DetectorTask of config.task (builds a fresh network)."""
    return {"landmarks": LandmarkTask, "detector": DetectorTask}[config.task](config, device)
