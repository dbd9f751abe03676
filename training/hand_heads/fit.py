"""Encode labelled crops with the frozen trunk, train the hand heads on the codes, measure them.

The trunk (LandmarkNet.encode) is not trained, so each crop is encoded once and the heads
train on the cached 8x8 codes for many epochs in seconds. Losses: binary cross-entropy of
presence on every crop, and of the back of the hand (the camera sees the back, not the
palm) on the crops that show a hand of known side. Handedness is measured as the runtime
derives it: from the back output and the layout of the network's own landmarks
(runtime/hand_side.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from tqdm import tqdm

from models.landmark_net import HandHeads, LandmarkNet
from training.augment import camera_effects
from training.evaluation.data import EvalData, read_samples
from training.hand_heads.crops import UNKNOWN, CropLabel, background_crops, crop_pixels, hand_crops
from training.hand_heads.pipeline_crops import pipeline_crops
from runtime.hand_side import palm_facing_side
from runtime.heatmaps import decode_heatmaps
from runtime.pipeline import HandPipeline
from training.loops.tasks import hand_heads_loss, to_input


@dataclass
class CodedCrops:
    """Encoded crops: codes (N, C, 8, 8) float16, presence (N,) int64, right (N,) int64 (-1
    unknown), palm_rule (N,) int64 (runtime/hand_side.py palm_facing_side of the crop's
    labelled hand, -1 without one), landmark_rule (N,) int64 (the same of the network's own
    landmarks in the crop, -1 without a labelled hand), from_pipeline (N,) bool (the crop of
    a detection, training/hand_heads/pipeline_crops.py)."""

    codes: torch.Tensor
    presence: torch.Tensor
    right: torch.Tensor
    palm_rule: torch.Tensor
    landmark_rule: torch.Tensor
    from_pipeline: torch.Tensor

    @property
    def back(self) -> torch.Tensor:
        """(N,) int64 labels of the back output: 1 the crop shows the back of its hand, 0 its
        palm, -1 where the side is unknown or there is no hand."""
        known = self.right != UNKNOWN
        return torch.where(known, (self.right != self.palm_rule).long(), torch.full_like(self.right, UNKNOWN))

    def counts(self) -> dict:
        """{"crops", "hands", "no_hand", "right", "left", "pipeline_hands", "pipeline_no_hand"} of the set."""
        detected = self.presence[self.from_pipeline]
        return {"crops": len(self.presence), "hands": int(self.presence.sum()),
                "no_hand": int((self.presence == 0).sum()), "right": int((self.right == 1).sum()),
                "left": int((self.right == 0).sum()), "pipeline_hands": int(detected.sum()),
                "pipeline_no_hand": int((detected == 0).sum())}


@torch.no_grad()
def encode(network: LandmarkNet, crops: list[np.ndarray], hands: list[bool]) -> tuple[torch.Tensor, torch.Tensor]:
    """(N) crops (3, 256, 256) uint8 RGB, and whether each shows a labelled hand -> ((N, C, 8,
    8) float16 codes of the trunk, (N,) int64 palm_facing_side of the landmarks the network
    finds in each crop with a hand, UNKNOWN in the others, which are not decoded)."""
    network.eval()
    batch = torch.from_numpy(np.stack(crops))
    codes = network.encode(to_input(batch, torch.device("cpu"), channels_last=False))
    sides = torch.full((len(crops),), UNKNOWN, dtype=torch.int64)
    with_hand = torch.tensor(hands, dtype=torch.bool)
    if with_hand.any():
        heatmaps = network.head(network.decoder(codes[with_hand])).numpy()
        sides[with_hand] = torch.tensor([palm_facing_side(decode_heatmaps(maps)[:, :2]) for maps in heatmaps])
    return codes.half(), sides


def code_datasets(network: LandmarkNet, datasets: list[EvalData], seed: int, per_background: int,
                  mirror_share: float, batch: int = 32, desc: str = "crops", camera: float = 0.0,
                  pipeline: HandPipeline | None = None) -> CodedCrops:
    """Crops of every sample of the datasets (hand_crops, or background_crops for a sample
    without hands, and with a pipeline the crops of its detections, pipeline_crops),
    encoded batch by batch; camera: the share of crops, hands and no-hand crops alike, given
    training/augment.py's camera effects (motion blur, defocus, low light, noise, JPEG), so
    that presence learns blurred hands without blur meaning "hand"."""
    rng = np.random.default_rng(seed)
    codes, sides, presence, right, palm_rule, pending, pending_hands = [], [], [], [], [], [], []
    from_pipeline = []

    def flush():
        if pending:
            batch_codes, batch_sides = encode(network, pending, pending_hands)
            codes.append(batch_codes)
            sides.append(batch_sides)
            pending.clear()
            pending_hands.clear()

    with tqdm(total=sum(d.count for d in datasets), desc=desc, unit="image") as bar:
        for data in datasets:
            for sample in read_samples(data):
                labels: list[CropLabel] = (hand_crops(sample, rng, mirror_share) if sample.hands
                                           else background_crops(sample, rng, per_background))
                detected = pipeline_crops(pipeline, sample, rng, mirror_share) if pipeline else []
                from_pipeline.extend([False] * len(labels) + [True] * len(detected))
                for label in labels + detected:
                    pending.append(degraded(crop_pixels(sample.image, label), rng, camera))
                    pending_hands.append(label.palm_rule != UNKNOWN)
                    presence.append(label.presence)
                    right.append(label.right)
                    palm_rule.append(label.palm_rule)
                    if len(pending) == batch:
                        flush()
                bar.update()
    flush()
    if not presence:
        raise ValueError("the data gave no crops: it has no labelled hands and no hand-free photos")
    return CodedCrops(torch.cat(codes), torch.tensor(presence), torch.tensor(right), torch.tensor(palm_rule),
                      torch.cat(sides), torch.tensor(from_pipeline, dtype=torch.bool))


def degraded(crop: np.ndarray, rng: np.random.Generator, camera: float) -> np.ndarray:
    """crop (3, H, W) uint8 with camera_effects applied with probability camera (same shape)."""
    if camera <= 0:
        return crop
    return np.ascontiguousarray(camera_effects(np.ascontiguousarray(crop.transpose(1, 2, 0)), rng, camera)
                                .transpose(2, 0, 1))


def losses(heads: HandHeads, crops: CodedCrops, index: torch.Tensor) -> torch.Tensor:
    """Presence BCE on the indexed crops plus back-of-the-hand BCE on those with a known side."""
    return hand_heads_loss(heads(crops.codes[index].float()), crops.presence[index].float(), crops.back[index])


@torch.no_grad()
def probabilities(heads: HandHeads, crops: CodedCrops, batch: int = 512) -> tuple[np.ndarray, np.ndarray]:
    """(presence (N,), back (N,)) float64 probabilities of the heads on the crops."""
    heads.eval()
    out = torch.cat([torch.sigmoid(heads(crops.codes[i:i + batch].float())) for i in range(0, len(crops.presence), batch)])
    heads.train()
    return out[:, 0].double().numpy(), out[:, 1].double().numpy()


def auc(positives: np.ndarray, negatives: np.ndarray) -> float:
    """Area under the ROC curve: P(a positive scores above a negative), ties counting half
    (NaN when either set is empty)."""
    if not len(positives) or not len(negatives):
        return float("nan")
    negatives = np.sort(negatives)
    below = np.searchsorted(negatives, positives, side="left")
    tied = np.searchsorted(negatives, positives, side="right") - below
    return float((below + 0.5 * tied).sum() / (len(positives) * len(negatives)))


def figures(heads: HandHeads, crops: CodedCrops) -> dict:
    """{"presence_auc", "pipeline_presence_auc" (on the crops of detections alone: NaN without
    them), "handedness_agreement" (share of known-side hands whose side the heads'
    back output and the network's landmarks give, as the runtime derives it), "back_accuracy"
    (share of them whose seen side, back or palm, the heads give), "heads_palm_rule" and
    "labels_palm_rule" (share of them where the heads' side, and the label, is the side the
    palm-facing rule gives: heads near 1 on a set whose labels are not learnt the 2D
    shortcut, not the hand), counts} of the heads on the crops."""
    presence, back = probabilities(heads, crops)
    hand = crops.presence.numpy() == 1
    detected = crops.from_pipeline.numpy()
    known = crops.right.numpy() != UNKNOWN
    seen_back = back[known] >= 0.5
    said = np.where(seen_back, 1 - crops.landmark_rule.numpy()[known], crops.landmark_rule.numpy()[known]) == 1
    labels, rule = crops.right.numpy()[known] == 1, crops.palm_rule.numpy()[known] == 1

    def share(values: np.ndarray) -> float:
        return float(values.mean()) if values.size else float("nan")

    return {"presence_auc": auc(presence[hand], presence[~hand]),
            "pipeline_presence_auc": auc(presence[hand & detected], presence[~hand & detected]),
            "handedness_agreement": share(said == labels),
            "back_accuracy": share(seen_back == (crops.back.numpy()[known] == 1)), "heads_palm_rule": share(said == rule), "labels_palm_rule": share(labels == rule), **crops.counts()}


def train_heads(heads: HandHeads, train: CodedCrops, val: CodedCrops, epochs: int, lr: float,
                batch: int, seed: int) -> tuple[dict, list[dict]]:
    """Adam on the heads for ``epochs`` passes over train; after each, figures on val. The heads
    end with the weights of the best epoch (highest presence AUC, then handedness agreement).
    Returns (best epoch's figures with "epoch", every epoch's figures)."""
    generator = torch.Generator().manual_seed(seed)
    optimizer = torch.optim.Adam(heads.parameters(), lr=lr, weight_decay=1e-4)
    history, best, best_state = [], None, None
    for epoch in tqdm(range(1, epochs + 1), desc="heads", unit="epoch"):
        order = torch.randperm(len(train.presence), generator=generator)
        for start in range(0, len(order), batch):
            loss = losses(heads, train, order[start:start + batch])
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
        scores = {"epoch": epoch, **figures(heads, val)}
        history.append(scores)
        if best is None or score(scores) > score(best):
            best, best_state = scores, {k: v.clone() for k, v in heads.state_dict().items()}
    heads.load_state_dict(best_state)
    return best, history


def score(figures_: dict) -> tuple[float, float]:
    """What chooses the epoch: presence AUC (on the crops of detections where the set has
    them: the pipeline reports a detection on its presence), then handedness agreement (NaN
    counts 0). Presence comes first: tracking acts on it, and handedness is only reported
    when it agrees with the teacher well enough (runtime/model_info.py HANDEDNESS_MIN_AGREEMENT)."""
    presence = figures_["pipeline_presence_auc"]
    if np.isnan(presence):
        presence = figures_["presence_auc"]
    return float(np.nan_to_num(presence)), float(np.nan_to_num(figures_["handedness_agreement"]))
