"""Palm detector of the peer backend: letterbox to 192x192, run, decode, weighted NMS.

The model (palm_detection_full.onnx) takes 1x192x192x3 NHWC RGB in [0, 1] and returns
raw regressors (1, 2016, 18) and score logits (1, 2016, 1). Per anchor the 18 values
are box centre x, y and width, height, then 7 keypoints (x, y), all in input pixels
relative to the anchor centre. Keypoint 0 is the wrist, keypoint 2 the middle-finger MCP.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from runtime.boxes import box_iou
from runtime.letterbox import Letterbox, Letterboxer, input_to_frame
from runtime.peer.anchors import PALM_INPUT_SIZE, palm_anchors

PALM_KEYPOINTS = 7
WRIST, MIDDLE_MCP = 0, 2
"""Palm keypoints that give the hand's rotation."""
SCORE_CLIP = 100.0
"""Logits are clipped to +-this before the sigmoid."""


@dataclass
class Palm:
    """One palm: box (4,) x1, y1, x2, y2, keypoints (7, 2) x, y (both float32, in the
    coordinates of the arrays they were decoded from), score in [0, 1]."""

    box: np.ndarray
    keypoints: np.ndarray
    score: float


def decode_palms(raw: np.ndarray, logits: np.ndarray, anchors: np.ndarray,
                 input_size: int = PALM_INPUT_SIZE) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Raw regressors (N, 18) and logits (N,) or (N, 1) with anchor centres (N, 2) in [0, 1].

    Returns boxes (N, 4) x1y1x2y2, keypoints (N, 7, 2) and scores (N,), float32, boxes and
    keypoints normalised to the input ([0, 1] from its left/top to its right/bottom edge).
    """
    raw = np.asarray(raw, dtype=np.float32).reshape(len(anchors), 4 + 2 * PALM_KEYPOINTS) / input_size
    centre = anchors + raw[:, 0:2]
    half = raw[:, 2:4] / 2
    boxes = np.concatenate([centre - half, centre + half], axis=1)
    keypoints = raw[:, 4:].reshape(-1, PALM_KEYPOINTS, 2) + anchors[:, None, :]
    logits = np.clip(np.asarray(logits, dtype=np.float32).reshape(-1), -SCORE_CLIP, SCORE_CLIP)
    return boxes, keypoints, 1.0 / (1.0 + np.exp(-logits))


def weighted_nms(boxes: np.ndarray, keypoints: np.ndarray, scores: np.ndarray, iou_threshold: float,
                 max_keep: int | None = None) -> list[Palm]:
    """MediaPipe-style weighted non-maximum suppression.

    boxes (N, 4), keypoints (N, K, 2), scores (N,). The best remaining box and all
    remaining boxes overlapping it by more than iou_threshold form a cluster; the cluster
    becomes one Palm whose box and keypoints are the score-weighted means of the
    cluster's and whose score is the best one's. Returns at most max_keep Palms, best first.
    """
    order = np.argsort(-np.asarray(scores, dtype=np.float64), kind="stable")
    palms: list[Palm] = []
    limit = len(order) if max_keep is None else max_keep
    while order.size and len(palms) < limit:
        in_cluster = box_iou(boxes[order[0]], boxes[order])[0] > iou_threshold
        in_cluster[0] = True
        cluster = order[in_cluster]
        weights = scores[cluster].astype(np.float64)[:, None]
        total = weights.sum()
        box = (boxes[cluster] * weights).sum(axis=0) / total
        points = (keypoints[cluster] * weights[:, :, None]).sum(axis=0) / total
        palms.append(Palm(box.astype(np.float32), points.astype(np.float32), float(scores[order[0]])))
        order = order[~in_cluster]
    return palms


def palms_to_frame(palms: list[Palm], box: Letterbox) -> list[Palm]:
    """Palms normalised to the letterboxed input -> the same palms in frame pixels."""
    size = np.array([box.input_w, box.input_h], dtype=np.float64)
    result = []
    for palm in palms:
        corners = input_to_frame(palm.box.reshape(2, 2) * size - 0.5, box)
        points = input_to_frame(palm.keypoints * size - 0.5, box)
        result.append(Palm(corners.reshape(4).astype(np.float32), points.astype(np.float32), palm.score))
    return result


class PalmDetector:
    """Runs the palm model: ``detect(frame) -> [Palm]`` in frame pixels, best first.

    session: a session of palm_detection_full.onnx (ForeignModelSession). threshold: least
    score; nms_iou: weighted-NMS overlap; max_palms: most palms kept.
    """

    def __init__(self, session, threshold: float = 0.5, nms_iou: float = 0.3, max_palms: int = 2) -> None:
        self.session = session
        self.threshold, self.nms_iou, self.max_palms = threshold, nms_iou, max_palms
        self.anchors = palm_anchors()
        self._letterbox = Letterboxer(PALM_INPUT_SIZE, PALM_INPUT_SIZE)

    def preprocess(self, frame: np.ndarray) -> tuple[np.ndarray, Letterbox]:
        """HxWx3 uint8 BGR frame -> (1x192x192x3 float32 RGB in [0, 1], Letterbox)."""
        canvas, box = self._letterbox(frame)
        rgb = cv2.cvtColor(canvas, cv2.COLOR_BGR2RGB)
        return (rgb.astype(np.float32) * (1.0 / 255.0))[None], box

    def infer(self, tensor: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Run the model; returns (raw regressors (2016, 18), logits (2016,))."""
        raw, logits = self.session.run(tensor).values()
        if raw.shape[-1] == 1:
            raw, logits = logits, raw
        return raw.reshape(len(self.anchors), -1), logits.reshape(-1)

    def postprocess(self, raw: np.ndarray, logits: np.ndarray, box: Letterbox) -> list[Palm]:
        """Decode, threshold, weighted NMS and map to frame pixels."""
        keep = logits > np.log(self.threshold / (1.0 - self.threshold))
        if not keep.any():
            return []
        boxes, keypoints, scores = decode_palms(raw[keep], logits[keep], self.anchors[keep])
        return palms_to_frame(weighted_nms(boxes, keypoints, scores, self.nms_iou, self.max_palms), box)

    def detect(self, frame: np.ndarray) -> list[Palm]:
        """All stages on one BGR frame."""
        tensor, box = self.preprocess(frame)
        return self.postprocess(*self.infer(tensor), box)
