"""Every setting of a training run, in one dataclass, and its command-line parser.

Defaults are the paper's recipe for the landmark network (Adam, learning rate 1e-2,
batch 64, 50 epochs, exponential decay after the first 3 epochs). Each field carries
its explanation in ``help``; ``python -m training.train landmarks --help`` prints them.
Each setting maps onto one ``--kebab-case`` option: TrainConfig's own fields, and those
of its nested augmentations (crop_augment: CropAugment, --aug-NAME; frame_augment:
FrameAugment, --det-NAME; the SharedAugment ones --aug-NAME for both). Saved configs
(config.json, checkpoints) are the flat dict of those names (to_dict / from_dict).
"""

from __future__ import annotations

import argparse
import copy
import json
from dataclasses import MISSING, dataclass, field, fields

from runtime.errors import InputError

TASKS = ("landmarks", "detector")


class ConfigError(InputError, ValueError):
    """A setting is invalid; the message says which and what to do."""


def setting(default, help: str):
    """A dataclass field with a default and an explanation (shown by --help)."""
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda: type(default)(default), metadata={"help": help})
    return field(default=default, metadata={"help": help})


@dataclass(frozen=True, kw_only=True)
class SharedAugment:
    """Random changes both networks' inputs get (options --aug-NAME)."""

    flip: float = setting(0.5, "probability of a horizontal flip, both networks (a "
                               "flipped hand's handedness is swapped)")
    color: float = setting(0.3, "strength of brightness / contrast / saturation jitter, "
                                "both networks (0: none)")
    blur: float = setting(0.2, "probability of a Gaussian blur, sigma up to 1.5 px, both "
                               "networks")
    camera: float = setting(0.0, "probability of camera effects, both networks: exposure "
                                 "and colour casts, low light, motion blur, sensor noise, "
                                 "JPEG artefacts (training/augment.py CAMERA_EFFECTS)")


@dataclass(frozen=True, kw_only=True)
class CropAugment(SharedAugment):
    """Random changes of a landmark crop around the hand box (options --aug-NAME)."""

    scale: float = setting(0.25, "crop side multiplied by a factor in [1/(1+s), 1+s] "
                                 "(log-uniform)")
    rotation: float = setting(30.0, "crop rotated by an angle uniform in +-this, degrees")
    quarter_turn: float = setting(0.0, "probability that a crop is turned by one, two or three "
                                       "quarter turns more (sideways and downward hands)")
    shift: float = setting(0.1, "crop centre moved by up to this fraction of its side")
    upright: float = setting(0.0, "probability that a crop is first turned so that the hand's "
                                  "wrist -> middle-finger axis points up, as the runtime's "
                                  "rotated tracking crop turns it (else around the upright box)")


@dataclass(frozen=True, kw_only=True)
class FrameAugment(SharedAugment):
    """Random changes of a detector input: the window of the frame it sees (options
    --det-NAME; the shared ones --aug-NAME)."""

    crop_min: float = setting(0.3, "detector crops: smallest square window side as a "
                                   "fraction of the frame's larger side")
    crop_max: float = setting(1.2, "detector crops: largest window side (above 1 zooms "
                                   "out, padding with 0)")
    plain_prob: float = setting(0.25, "probability of the plain letterboxed frame instead "
                                      "of a random window")
    min_visible: float = setting(0.4, "a box cut by the crop is kept when at least this "
                                      "fraction of its area remains; below it the cut hand "
                                      "is an ignore region (neither hand nor background)")
    zoom_prob: float = setting(0.0, "detector crops: probability of a close-up window in "
                                    "which one hand fills --det-zoom-fill-min..max of the side")
    zoom_fill_min: float = setting(0.6, "close-up windows: smallest share of the window side "
                                        "the hand's longer side fills")
    zoom_fill_max: float = setting(1.0, "close-up windows: largest share (above 1 cuts the hand)")
    mosaic_prob: float = setting(0.0, "probability of a 2x2 mosaic of four augmented frames "
                                      "(small hands, mixed backgrounds)")
    quarter_turn: float = setting(0.0, "probability that a detector input is turned by one, "
                                       "two or three quarter turns (hands pointing down or "
                                       "sideways, cameras held upside down)")


AUGMENT_PREFIXES = {"crop_augment": "aug_", "frame_augment": "det_"}
"""TrainConfig's nested augmentation fields and the prefix of their own settings' names."""
SHARED_PREFIX = "aug_"
"""Prefix of the SharedAugment settings' names, in both nested augmentations."""
SHARED_AUGMENT = tuple(f.name for f in fields(SharedAugment))


def setting_name(group: str, name: str) -> str:
    """The flat name (and --option) of field ``name`` of the nested augmentation ``group``."""
    return (SHARED_PREFIX if name in SHARED_AUGMENT else AUGMENT_PREFIXES[group]) + name


def flat_fields() -> dict:
    """Flat setting name -> (nested group or None, its dataclass Field), in TrainConfig
    order: one entry per command-line option (a shared augmentation setting once)."""
    flat = {}
    for f in fields(TrainConfig):
        if f.name in AUGMENT_PREFIXES:
            for inner in fields(f.default_factory):
                flat.setdefault(setting_name(f.name, inner.name), (f.name, inner))
        else:
            flat[f.name] = (None, f)
    return flat


@dataclass
class TrainConfig:
    """A training run of the landmark network or the hand detector."""

    # --- what to train, on what, where to write -------------------------------------
    task: str = setting("landmarks", "which network: 'landmarks' (heatmap net) or 'detector' (SSD)")
    data: list = setting([], "training dataset spec (training.datasets.open_dataset); repeat "
                             "--data to mix several sources")
    val_data: list = setting([], "validation dataset spec(s); when none are given the last "
                                 "--val-size items of the training data are held out")
    out: str = setting("runs/default", "run folder: checkpoint.pt, log.csv, curves.png, weights")
    resume: bool = setting(False, "continue the run in --out from its checkpoint.pt exactly "
                                  "where it stopped (same settings required)")
    overwrite: bool = setting(False, "replace the run already in --out (without --resume or this, "
                                     "a folder that holds a checkpoint.pt is refused)")
    arch: dict = setting({}, "JSON object of keyword arguments for the model constructor "
                             "(models.landmark_net.LandmarkNet / models.detector.DetectorNet)")
    init_weights: str = setting("", "start from these shipped weights (a models/weights/*.pt "
                                    "file of the same kind; its arch replaces --arch) instead "
                                    "of a random initialisation: fine-tuning, or carrying a "
                                    "run on from the weights of an earlier one")

    # --- optimisation (paper defaults) ----------------------------------------------
    epochs: int = setting(50, "number of passes over the training data")
    batch_size: int = setting(64, "images per optimiser step, summed over all processes")
    lr: float = setting(1e-2, "initial Adam learning rate")
    lr_decay_after: float = setting(3.0, "epochs trained at the initial learning rate before "
                                         "the exponential decay starts")
    lr_decay: float = setting(0.9, "learning-rate factor per epoch after --lr-decay-after "
                                   "(applied smoothly, every step)")
    warmup_steps: int = setting(0, "linear learning-rate warm-up over this many first steps; "
                                   "when fine-tuning from --init-weights a few hundred keep "
                                   "Adam's first steps from undoing the weights")
    weight_decay: float = setting(0.0, "Adam L2 weight decay")
    grad_clip: float = setting(0.0, "clip the gradient norm to this value (0: no clipping)")
    ema_decay: float = setting(0.0, "validate and write the exponential moving average of the "
                                    "weights with this decay per step (0: the weights themselves); "
                                    "0.998 averages about the last 500 steps and steadies fine-tuning")
    epoch_size: int = setting(0, "training items per epoch (0: the whole training source); "
                                 "use it with on-the-fly synthetic sources")
    val_size: int = setting(256, "validation items evaluated after every epoch")
    max_steps: int = setting(0, "stop after this many optimiser steps in total (0: no limit); "
                                "a checkpoint is written when it stops")
    seed: int = setting(0, "seed of shuffling, augmentation and weight initialisation")

    # --- landmark network -----------------------------------------------------------
    heatmap_sigma: float = setting(2.0, "Gaussian sigma of the heatmap targets, heatmap pixels")
    heatmap_foreground_weight: float = setting(
        10.0, "heatmap MSE: a pixel's error weighs 1 + this * its target value, so the "
              "peaks are learnt early instead of a long plateau of all-zero heatmaps")
    invisible_weight: float = setting(0.0, "loss weight of keypoints marked not visible "
                                           "(1 for visible ones)")
    pck_threshold: float = setting(0.2, "validation PCK threshold, fraction of max(w, h) of "
                                        "the ground-truth hand box")
    hand_heads_weight: float = setting(1e-3, "weight of the presence and handedness "
                                             "cross-entropies of a landmark network with hand heads "
                                             "(arch hand_heads, or init weights that have them) "
                                             "against the heatmap loss (their gradients on the trunk "
                                             "are about 2000x the heatmap loss's at weight 1); 0 "
                                             "leaves the heads as they are")
    negative_share: float = setting(0.0, "share of landmark training crops that show no hand "
                                         "(slid off a hand, or windows of hand-free samples such "
                                         "as backgrounds:): their presence target is 0 and "
                                         "their heatmaps are not trained; needs hand heads")

    # --- augmentation (--aug-* and --det-* options, see CropAugment / FrameAugment) ---
    crop_augment: CropAugment = field(default_factory=CropAugment,
                                      metadata={"help": "random changes of a landmark crop"})
    frame_augment: FrameAugment = field(default_factory=FrameAugment,
                                        metadata={"help": "random changes of a detector input"})

    # --- detector: anchor matching and losses ---------------------------------------
    iou_positive: float = setting(0.5, "anchors with IoU >= this to a hand box are positives "
                                       "(the best anchor of every box is positive too)")
    positive_top_k: int = setting(1, "each hand box's K anchors of highest IoU are positives too "
                                     "where that IoU is at least 0.3 (training/anchors_match.py; "
                                     "1: only its best anchor)")
    cls_loss: str = setting("hnm", "detector classification loss: 'hnm' (cross-entropy with "
                                   "hard-negative mining) or 'focal'")
    neg_pos_ratio: float = setting(3.0, "hard-negative mining: negatives kept per positive")
    focal_gamma: float = setting(2.0, "focal loss: focusing exponent")
    focal_alpha: float = setting(0.25, "focal loss: weight of the positive class")
    box_weight: float = setting(1.0, "weight of the smooth-L1 box loss against the "
                                     "classification loss")

    # --- system ---------------------------------------------------------------------
    device: str = setting("auto", "'auto' (cuda when available, else cpu), 'cpu' or 'cuda'")
    threads: int = setting(0, "torch intra-op threads per process (0: cores / processes)")
    workers: int = setting(-1, "DataLoader worker processes per process (-1: automatic, "
                               "0: load in the main process)")
    channels_last: bool = setting(True, "NHWC memory format for the network (faster convs "
                                        "on CPU and tensor cores)")
    fold_bn: bool = setting(False, "fold each BatchNorm into the convolution before it, its "
                                   "statistics frozen at the initial weights' (training.batchnorm_"
                                   "folding): steps about 1.3x faster on CPU; for fine-tuning "
                                   "(--init-weights or --resume) only; weights files keep the usual layout")
    freeze_early: bool = setting(False, "freeze the network's high-resolution front (its layers at "
                                        "strides 2 and 4, about one percent of the parameters; training.layer_"
                                        "freezing): with --fold-bn, steps about 1.6x (landmarks) to 2x "
                                        "(detector) faster than float32 on CPU; for fine-tuning "
                                        "(--init-weights or --resume) only")
    amp: bool = setting(True, "bfloat16 autocast on CUDA (ignored on CPU)")
    cpu_amp: bool = setting(False, "bfloat16 autocast on CPU too (validation stays float32): "
                                   "1.3x faster for the landmark net on an AMX CPU, slightly "
                                   "slower for the detector; ignored, with a warning, on CPUs "
                                   "without bfloat16 instructions (there it is ~25x slower); "
                                   "measure yours with benchmarks/train_speed.py")
    checkpoint_every: int = setting(200, "also write checkpoint.pt every this many steps "
                                         "(0: only at epoch ends)")
    log_every: int = setting(10, "steps between rows of log.csv and progress-bar updates")
    progress: bool = setting(True, "show tqdm progress bars")

    def validate(self) -> None:
        """Raise ConfigError naming the first setting that cannot work."""
        values = self.to_dict()
        if self.task not in TASKS:
            raise ConfigError(f"unknown task {self.task!r}: use one of {', '.join(TASKS)}")
        if not self.data:
            raise ConfigError("no training data: pass at least one --data SPEC")
        positive = ("epochs", "batch_size", "lr", "lr_decay", "heatmap_sigma", "pck_threshold",
                    "det_crop_min", "det_crop_max", "neg_pos_ratio")
        for name in positive:
            if not values[name] > 0:
                raise ConfigError(f"--{name.replace('_', '-')} must be > 0, got {values[name]}")
        non_negative = ("lr_decay_after", "warmup_steps", "weight_decay", "grad_clip", "epoch_size", "val_size",
                        "max_steps", "invisible_weight", "heatmap_foreground_weight", "aug_scale", "aug_rotation", "aug_shift",
                        "aug_color", "threads", "checkpoint_every", "box_weight", "focal_gamma", "hand_heads_weight")
        for name in non_negative:
            if values[name] < 0:
                raise ConfigError(f"--{name.replace('_', '-')} must be >= 0, got {values[name]}")
        for name in ("aug_flip", "aug_blur", "aug_camera", "aug_upright", "det_plain_prob", "det_min_visible",
                     "det_zoom_prob", "det_mosaic_prob", "iou_positive", "focal_alpha", "negative_share"):
            if not 0.0 <= values[name] <= 1.0:
                raise ConfigError(f"--{name.replace('_', '-')} must be in [0, 1], got {values[name]}")
        if self.positive_top_k < 1:
            raise ConfigError(f"--positive-top-k must be at least 1, got {self.positive_top_k}")
        if not 0.0 <= self.ema_decay < 1.0:
            raise ConfigError(f"--ema-decay must be in [0, 1), got {self.ema_decay}")
        if self.frame_augment.crop_min > self.frame_augment.crop_max:
            raise ConfigError("--det-crop-min must not exceed --det-crop-max")
        if not 0 < self.frame_augment.zoom_fill_min <= self.frame_augment.zoom_fill_max:
            raise ConfigError("--det-zoom-fill-min must be > 0 and not exceed --det-zoom-fill-max")
        if self.fold_bn and not (self.init_weights or self.resume):
            raise ConfigError("--fold-bn freezes the BatchNorm statistics of the weights it starts from: "
                              "give trained --init-weights (or --resume a --fold-bn run), or leave it off")
        if self.freeze_early and not (self.init_weights or self.resume):
            raise ConfigError("--freeze-early keeps the first layers of the weights it starts from: "
                              "give trained --init-weights (or --resume a --freeze-early run), or leave it off")
        if self.cls_loss not in ("hnm", "focal"):
            raise ConfigError(f"--cls-loss must be 'hnm' or 'focal', got {self.cls_loss!r}")
        if self.device not in ("auto", "cpu", "cuda"):
            raise ConfigError(f"--device must be auto, cpu or cuda, got {self.device!r}")
        if self.workers < -1:
            raise ConfigError(f"--workers must be -1 (automatic) or >= 0, got {self.workers}")
        if self.log_every < 1:
            raise ConfigError(f"--log-every must be >= 1, got {self.log_every}")

    @property
    def augment(self) -> CropAugment | FrameAugment:
        """The augmentation of this run's network (crop_augment or frame_augment)."""
        return self.crop_augment if self.task == "landmarks" else self.frame_augment

    def to_dict(self) -> dict:
        """Plain JSON-serialisable copy of every setting, flat, keyed by option name
        (aug_scale, det_crop_min, ...; the format of config.json and checkpoints). The
        shared augmentation settings are those of this run's network (``augment``)."""
        flat = {}
        for name, (group, f) in flat_fields().items():
            holder = self if group is None else getattr(self, group)
            if group is not None and f.name in SHARED_AUGMENT:
                holder = self.augment
            flat[name] = copy.deepcopy(getattr(holder, f.name))
        return flat

    @classmethod
    def from_dict(cls, settings: dict) -> TrainConfig:
        """The config of a flat dict like to_dict's (missing settings keep their defaults;
        an aug_NAME shared setting goes to both augmentations). ConfigError on an unknown
        name."""
        known = flat_fields()
        unknown = sorted(set(settings) - set(known))
        if unknown:
            raise ConfigError(f"unknown setting(s) {', '.join(unknown)}: see "
                              "python -m training.train landmarks --help")
        top = {name: value for name, value in settings.items() if known[name][0] is None}
        for f in fields(cls):
            if f.name in AUGMENT_PREFIXES:
                names = {inner.name: setting_name(f.name, inner.name) for inner in fields(f.default_factory)}
                top[f.name] = f.default_factory(**{inner: settings[name] for inner, name in names.items()
                                                   if name in settings})
        return cls(**top)


RESUME_MAY_CHANGE = ("resume", "overwrite", "epochs", "max_steps", "progress", "workers", "threads",
                     "device", "cpu_amp", "log_every", "checkpoint_every")
"""Settings a resumed run may change; all others must equal the checkpoint's."""


def _json_object(text: str) -> dict:
    try:
        value = json.loads(text)
    except json.JSONDecodeError as err:
        raise argparse.ArgumentTypeError(f"not valid JSON ({err.msg}): {text!r}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"expected a JSON object like '{{\"width\": 16}}', got {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    """argparse parser with one option per flat setting (flat_fields; task is positional)."""
    parser = argparse.ArgumentParser(
        prog="python -m training.train",
        description="Train the FastHand landmark network or hand detector. Runs on CPU, one "
                    "GPU, or many GPUs/machines under torchrun.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument("task", choices=TASKS, help="which network to train")
    for name, (_, f) in flat_fields().items():
        if name == "task":
            continue
        option = "--" + name.replace("_", "-")
        default = f.default if f.default is not MISSING else f.default_factory()
        helptext = f.metadata["help"]
        if f.type == "bool":
            parser.add_argument(option, action=argparse.BooleanOptionalAction, default=default,
                                help=helptext)
        elif f.type == "list":
            parser.add_argument(option, action="append", default=None, metavar="SPEC", help=helptext)
        elif f.type == "dict":
            parser.add_argument(option, type=_json_object, default=default, metavar="JSON",
                                help=helptext)
        else:
            kind = {"int": int, "float": float, "str": str}[f.type]
            parser.add_argument(option, type=kind, default=default, help=helptext)
    return parser


def parse_config(argv: list[str] | None = None) -> TrainConfig:
    """Parse command-line arguments into a validated TrainConfig.

    Bad syntax exits with code 2 through argparse; bad values raise ConfigError.
    """
    args = vars(build_parser().parse_args(argv))
    for name, (_, f) in flat_fields().items():
        if f.type == "list" and args[name] is None:
            args[name] = []
    config = TrainConfig.from_dict(args)
    config.validate()
    return config
