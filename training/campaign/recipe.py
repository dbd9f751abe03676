"""What a campaign trains on and is judged by: one dataclass, and the commands it runs.

Data sets (all specs of training/datasets/registry.py):
- training: synthetic hands composited onto the ``train`` split of real backgrounds,
  teacher-labelled real footage (``make distill``: DISTILLED/train), the hand-free
  background photos as negatives (for the landmark network's presence head, with crops
  slid off the real hands) and, for the detector, those real hands pasted onto the
  backgrounds at every scale (``paste:``);
- selection (chooses snapshots, ship decisions and thresholds): DISTILLED/val, whole
  sources never trained on (two since 2026-12-23: on one alone, a detector's gain and its
  calibrated threshold did not carry over to the others), and the ``val`` split of the
  backgrounds, on which every detection is a false hand that counts against the detector's AP;
- report (chooses nothing): real_val (human labels), DISTILLED/test (other whole sources,
  held-out videos among them), held-out synthetic data, the ``test`` split of the
  backgrounds (false positives), and frames of held-out videos on which FastHand and the
  teacher find a hand (when the teacher's files are in peer_models).
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass, field
from pathlib import Path

NETWORKS = ("landmarks", "detector")
LR_SCALES = {"landmarks": 0.33, "detector": 0.1}
"""Default multiplier of each network's recipe learning rate (LANDMARK_OPTIONS, DETECTOR_OPTIONS)
for fine-tuning the shipped weights, chosen on the selection set (models/weights/README.md):
the full rates only pulled both networks away from it (2026-12-21); at 0.33 the detector
peaked within 250 steps and fell, at 0.1 its selection AP rose from 0.865 to 0.875 (judged)
by step 1000 (2026-12-21, fourth session); the landmarks gained at neither 0.33 nor 0.1
(0.892 -> 0.891 both times, 40-76 minutes)."""
SYNTHETIC_SHARES = {"landmarks": 0.475, "detector": 0.0}
"""Default share of synthetic samples (synth-crops, synth-frames) in each network's training
mix (training_data). The detector's was 0.3 until 2026-12-23. Without synthetic frames
(teacher-labelled frames, pasted hands and hand-free photos 7:4:3) its selection AP rose
steadily where six campaigns with them had gained at most 0.001: on dwivedi1997 alone 0.863
-> 0.893, a gain the held-out sets did not share (taken back), then on the two-source
selection set 0.893 -> 0.903, shipped, with held-out video frames 0.929 -> 0.957
(models/weights/README.md). The landmark network without synthetic crops fell on the
selection set (0.880 -> 0.877 in 640 steps), so it keeps them."""
ROTATIONS = 0.3
"""Default CampaignConfig.rotations: the share of turned inputs the 2026-12-24 (third
session) landmarks were trained with."""
SELECTION_METRIC = {"landmarks": ("landmarks", "pck@0.2_box"), "detector": ("detector", "ap@0.5")}
"""Per network: (section, key) of a training.evaluate report that decides shipping."""


@dataclass
class CampaignConfig:
    """Every setting of one campaign; defaults suit this project's 2-core CPU.

    minutes: training time of each network (both run at once). networks: which to train.
    run_dir: the campaign's folder (one sub-folder per network, logs, campaign.json).
    resume: continue the runs already in run_dir instead of starting from shipped weights.
    skip_training: only judge, ship and report the runs already in run_dir.
    max_steps: stop each network after this many steps (0: only the clock stops it).
    min_gain: the selection metric must beat the shipped weights by more than this.
    min_pipeline_gain: the calibrated pipeline F1 of the new pair on the selection set must
    beat the replaced pair's by more than this, or the replaced files go back in place
    (training/campaign/pipeline_gate.py). On its 1030 hands one hand more found moves F1 by
    about 0.0005; 0.002 asks for a few hands.
    lr_scale: multiplies both networks' learning rates; None: each network's LR_SCALES.
    synthetic_share: share of synthetic samples in both networks' mixes (training_data);
    None: each network's SYNTHETIC_SHARES.
    fold_bn: train with each BatchNorm folded into its convolution (training.batchnorm_folding):
    faster steps, BatchNorm statistics frozen at the shipped weights' (on since 2026-12-21: at
    the same rate and seed the detector gained selection AP with it and lost none without).
    freeze_early: train with each network's high-resolution front frozen
    (training.layer_freezing, --freeze-early): steps 1.6x (landmarks) to 2x (detector)
    faster than float32, the first layers kept as the shipped weights have them (on since
    the fourth 2026-12-24 session: two landmark runs from the same weights and seed, with and
    without it, validated alike at steps 128 and 256, docs/speed.md).
    threads / workers: torch threads and loader processes per network.
    source_power: None: the teacher-labelled training images are drawn uniformly (a source
    holding 44% of them is 44% of the real samples); a power p in [0, 1]: each whole source
    is drawn in proportion to its size ** p (``labels-by-source:``, training/datasets/labels.py).
    balance_views: within each teacher-labelled source, images with the back of a hand in
    view and the others are drawn equally often (``labels-by-source:...:views``): 30% of the
    draws showed a back of the hand at source power 0.5 (21% of the training hands), 48% of
    the selection set's hands do.
    rotations: turned inputs: probability of a quarter, half or three-quarter turn of each
    detector input (--det-quarter-turn) and landmark crop (--aug-quarter-turn, besides its
    +-30 degrees), and of a pasted hand turned by up to +-180 degrees (``paste:...:ROTATE``);
    0: hands about as the sources hold them, as every run before the third 2026-12-24
    session trained, which left hands pointing sideways or down missed more often and their
    landmarks worse. At ROTATIONS (0.3) the landmarks rose on the selection set for the
    first time since 2026-12-21 (0.914 -> 0.921 in 1536 steps, models/weights/README.md).
    seed: seed of the synthetic data, shuffling and augmentation; campaign_config draws a new
    one per campaign (recorded in campaign.json) so that campaigns resuming from the same
    weights do not replay the same sample stream.
    """

    minutes: float = 60.0
    networks: tuple[str, ...] = NETWORKS
    run_dir: Path = Path("runs/campaign")
    resume: bool = False
    skip_training: bool = False
    max_steps: int = 0
    min_gain: float = 0.0
    min_pipeline_gain: float = 0.002
    lr_scale: float | None = None
    synthetic_share: float | None = None
    fold_bn: bool = True
    freeze_early: bool = True
    source_power: float | None = None
    balance_views: bool = False
    rotations: float = ROTATIONS
    threads: int = 1
    workers: int = 1
    seed: int = 6
    weights_dir: Path = Path("models/weights")
    card: Path = Path("models/weights/README.md")
    exports: Path = Path("exports")
    distilled: Path = Path("data/distilled")
    backgrounds: Path = Path("../shared/data/backgrounds")
    real_val: Path = Path("../shared/data/real_val")
    held_out_videos: Path = Path("../shared/data/real_unlabelled/dexsuite__dex-retargeting")
    peer_models: Path = Path("peer_models")
    synthetic_report_size: tuple[int, int] = (300, 100)
    trained_on: str = "2-core CPU, no GPU"
    python: str = field(default=sys.executable)

    def learning_rate_scale(self, kind: str) -> float:
        """What ``kind``'s recipe learning rate is multiplied by: lr_scale, else LR_SCALES[kind]."""
        return LR_SCALES[kind] if self.lr_scale is None else self.lr_scale

    def synthetic_share_of(self, kind: str) -> float:
        """The share of synthetic samples in ``kind``'s mix: synthetic_share, else SYNTHETIC_SHARES[kind]."""
        return SYNTHETIC_SHARES[kind] if self.synthetic_share is None else self.synthetic_share

    def recipe(self) -> dict:
        """The mix settings in effect, for the campaign's summary: {"source_power": p or None,
        "balance_views": bool, "rotations": float, "networks": {network: {"synthetic_share",
        "lr_scale"}} of the networks trained}."""
        return {"source_power": self.source_power, "balance_views": self.balance_views, "rotations": self.rotations,
                "networks": {kind: {"synthetic_share": self.synthetic_share_of(kind),
                                    "lr_scale": self.learning_rate_scale(kind)} for kind in self.networks}}

    def selection_specs(self, kind: str = "detector") -> list[str]:
        """The selection set of one network: the held-out hands, and for the detector the
        held-out background photos too (the landmark network is only judged on hands)."""
        hands = [f"labels:{self.distilled / 'val'}"]
        return hands + [f"backgrounds:{self.backgrounds}:val"] if kind == "detector" else hands

    def report_specs(self) -> dict[str, str]:
        """Report set name -> dataset spec, for those whose files are present."""
        crops, frames = self.synthetic_report_size
        specs = {"real_val": f"labels:{self.real_val}", "test": f"labels:{self.distilled / 'test'}",
                 "synthetic_crops": f"synth-crops:{crops}:4242", "synthetic_frames": f"synth-frames:{frames}:4242",
                 "backgrounds_test": f"backgrounds:{self.backgrounds}:test"}
        present = {"real_val": self.real_val.is_dir(), "test": (self.distilled / "test" / "labels.json").is_file(),
                   "backgrounds_test": self.backgrounds.is_dir()}
        return {name: spec for name, spec in specs.items() if present.get(name, True)}


LANDMARK_OPTIONS = ["--epochs", "1000", "--epoch-size", "4096", "--batch-size", "32", "--lr", "1.5e-4",
                    "--warmup-steps", "100", "--lr-decay-after", "0", "--lr-decay", "0.97",
                    "--invisible-weight", "0.5", "--aug-camera", "0.3", "--cpu-amp", "--ema-decay", "0.998"]
JOINT_HEADS_OPTIONS = ["--hand-heads-weight", "1e-3", "--negative-share", "0.2"]
"""Added for landmark weights with hand heads: the heads train with the trunk, on crops of
which a fifth of the real ones are slid off the hand (and the background photos of the mix)."""
DETECTOR_OPTIONS = ["--epochs", "1000", "--epoch-size", "4000", "--batch-size", "16", "--lr", "3e-4",
                    "--warmup-steps", "200", "--lr-decay-after", "0", "--lr-decay", "0.97",
                    "--aug-camera", "0.3", "--det-zoom-prob", "0.25", "--det-mosaic-prob", "0.15",
                    "--ema-decay", "0.998"]


HEADS_BACKGROUND_SHARE = 0.05
"""Share of hand-free photos in the landmark mix when its hand heads train."""
DETECTOR_REAL_MIX = (("real", 7 / 14), ("paste", 4 / 14), ("backgrounds", 3 / 14))
"""The detector's non-synthetic samples: teacher-labelled frames, real hands pasted onto
backgrounds, hand-free photos; their weights are scaled to 1 - the synthetic share."""


def training_data(kind: str, config: CampaignConfig, hand_heads: bool = False) -> list[str]:
    """The weighted --data specs of one network's training mix (hand_heads: the landmark
    network's heads train too, on hand-free photos among the rest). The synthetic share
    (CampaignConfig.synthetic_share_of) is taken first; specs of weight 0 are left out."""
    train = config.distilled / "train"
    if config.source_power is None and not config.balance_views:
        real = f"labels:{train}"
    else:
        power = 1.0 if config.source_power is None else config.source_power
        real = f"labels-by-source:{train}:{power:g}" + (":views" if config.balance_views else "")
    synthetic = config.synthetic_share_of(kind)
    if kind == "landmarks":
        backgrounds = HEADS_BACKGROUND_SHARE if hand_heads else 0.0
        weighted = [(f"synth-crops:10000000:{config.seed}:{config.backgrounds}", synthetic),
                    (real, 1.0 - backgrounds - synthetic), (f"backgrounds:{config.backgrounds}", backgrounds)]
    else:
        paste = f"paste:{train}:{config.backgrounds}:10000000:{config.seed}"
        paste += f":{config.rotations:g}" if config.rotations else ""
        specs = {"real": real, "paste": paste,
                 "backgrounds": f"backgrounds:{config.backgrounds}"}
        weighted = [(f"synth-frames:10000000:{config.seed}:{config.backgrounds}", synthetic)]
        weighted += [(specs[name], weight * (1.0 - synthetic)) for name, weight in DETECTOR_REAL_MIX]
    return [f"{spec}@{weight:.4g}" for spec, weight in weighted if weight > 0]


def scaled_learning_rate(options: list[str], scale: float) -> list[str]:
    """A copy of training options whose ``--lr`` value is multiplied by scale."""
    scaled = list(options)
    index = scaled.index("--lr") + 1
    scaled[index] = f"{float(scaled[index]) * scale:.3g}"
    return scaled


def train_command(kind: str, config: CampaignConfig, init_weights: Path, hand_heads: bool = False) -> list[str]:
    """The ``python -m training.train`` command of one network (argv list); hand_heads: the
    landmark init_weights have hand heads, which then train with the trunk."""
    command = [config.python, "-m", "training.train", kind]
    for spec in training_data(kind, config, hand_heads):
        command += ["--data", spec]
    for spec in config.selection_specs(kind):
        command += ["--val-data", spec]
    command += ["--val-size", "100000",
                "--init-weights", str(init_weights), "--out", str(config.run_dir / kind)]
    command += scaled_learning_rate(LANDMARK_OPTIONS if kind == "landmarks" else DETECTOR_OPTIONS,
                                    config.learning_rate_scale(kind))
    if kind == "landmarks" and hand_heads:
        command += JOINT_HEADS_OPTIONS
    if config.rotations:
        command += ["--det-quarter-turn" if kind == "detector" else "--aug-quarter-turn", f"{config.rotations:g}"]
    if config.fold_bn:
        command.append("--fold-bn")
    if config.freeze_early:
        command.append("--freeze-early")
    command += ["--seed", str(config.seed), "--threads", str(config.threads), "--workers", str(config.workers), "--no-progress"]
    if config.max_steps:
        command += ["--max-steps", str(config.max_steps)]
    if config.resume:
        command.append("--resume")
    return command


FOLLOW_MAX_FRAMES = 120
"""Frames of each training-source video the follow confidence is chosen on."""


def training_videos(config: CampaignConfig) -> list[Path]:
    """The videos of the sources DISTILLED/train was distilled from (its info.json), where
    they still exist: the clips the follow confidence is chosen on (the held-out sources'
    videos are reported on instead)."""
    from training.media import VIDEO, find_media

    info = config.distilled / "train" / "info.json"
    if not info.is_file():
        return []
    sources = json.loads(info.read_text()).get("config", {}).get("sources", [])
    return [media.path for source in sources if Path(source).exists()
            for media in find_media(source) if media.kind == VIDEO]


def follow_command(config: CampaignConfig, landmarks: Path, clips: list[Path]) -> list[str]:
    """The ``python -m training.calibrate_follow`` command that chooses the landmarks weights'
    follow confidence on clips (against the teacher) and writes it into them."""
    return [config.python, "-m", "training.calibrate_follow", "--exports", str(config.exports),
            "--peer-models", str(config.peer_models), "--max-frames", str(FOLLOW_MAX_FRAMES),
            "--threads", str(config.threads), "--write-weights", str(landmarks),
            "--json", str(config.run_dir / "follow_calibration.json"), "--clips", *map(str, clips)]


HEADS_TRAINING_LIMIT = 2000
"""Teacher-labelled images (and as many background photos) whose crops train the hand heads."""
HEADS_BACKGROUND_WINDOWS = 6
"""Hand-free windows cut from each background photo for the heads' presence (1 before the fourth
2026-12-24 session: on its landmark trunk, heads refitted with 6 gave the calibrated pipeline a
selection F1 of 0.946 against 0.943 with 1, models/weights/README.md)."""


def hand_heads_command(config: CampaignConfig, weights: Path, out: Path, exports: Path | None = None) -> list[str]:
    """The ``python -m training.hand_heads`` command that gives the landmark weights their
    presence and handedness heads again after their trunk changed: trained on the training
    hands and backgrounds, chosen on the selection set's, measured on the test set's; with
    exports (a folder of the detector and these landmarks), on the crops of that detector's
    detections too."""
    backgrounds = f"backgrounds:{config.backgrounds}"
    train = config.distilled / "train"
    hands = f"labels-by-source:{train}:1:views" if config.balance_views else f"labels:{train}"
    return [config.python, "-m", "training.hand_heads", "--weights", str(weights), "--out", str(out),
            "--data", hands, "--data", f"{backgrounds}:train",
            "--val-data", f"labels:{config.distilled / 'val'}", "--val-data", f"{backgrounds}:val",
            "--report-data", f"labels:{config.distilled / 'test'}", "--report-data", f"{backgrounds}:test",
            "--limit", str(HEADS_TRAINING_LIMIT), "--per-background", str(HEADS_BACKGROUND_WINDOWS), "--seed", str(config.seed),
            "--threads", str(config.threads), *(["--exports", str(exports)] if exports else [])]


def missing_inputs(config: CampaignConfig) -> list[str]:
    """What the campaign needs but cannot find, each with what to do (empty when ready)."""
    problems = []
    for split in ("train", "val"):
        if not (config.distilled / split / "labels.json").is_file():
            problems.append(f"{config.distilled / split}/labels.json is missing: run `make distill` first")
    if not config.backgrounds.is_dir():
        problems.append(f"background photos {config.backgrounds} not found: pass --backgrounds DIR")
    if config.source_power is not None and not 0.0 <= config.source_power <= 1.0:
        problems.append(f"--source-power must be in [0, 1], got {config.source_power}")
    if not 0.0 <= config.rotations <= 1.0:
        problems.append(f"--rotations must be a probability in [0, 1], got {config.rotations}")
    most = 1.0 - HEADS_BACKGROUND_SHARE
    if config.synthetic_share is not None and not 0.0 <= config.synthetic_share < most:
        problems.append(f"--synthetic-share must be in [0, {most:g}) (real samples must stay in the mix), "
                        f"got {config.synthetic_share}")
    unknown = [n for n in config.networks if n not in NETWORKS]
    if unknown:
        problems.append(f"unknown network(s) {', '.join(unknown)}: use {', '.join(NETWORKS)}")
    return problems
