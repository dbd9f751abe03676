"""Hand detector stage: letterbox -> detector network -> NMS -> boxes in frame pixels.

Tensors (docs/onnx_contract.md): input ``image`` 1x3xHxW float32 (letterboxed frame,
colour order and normalisation from the metadata); outputs ``boxes`` 1xNx4 float32
(x1, y1, x2, y2 normalised to [0, 1] of the input) and ``scores`` 1xN float32.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from runtime.boxes import box_area, nms
from runtime.frame_format import as_bgr_frame
from runtime.letterbox import Letterbox, Letterboxer, normalized_boxes_to_frame
from runtime.session import ModelSession
from runtime.tensors import TensorMaker

PRE_NMS_TOP_K = 100
"""Candidates kept (by score) before NMS, so untrained weights cannot make NMS slow."""


@dataclass
class Detection:
    """One detected hand: box (4,) float32 x1, y1, x2, y2 in frame pixels, score in [0, 1]."""

    box: np.ndarray
    score: float


def decode_detections(boxes: np.ndarray, scores: np.ndarray, letterbox: Letterbox, score_threshold: float,
                      nms_iou: float, max_detections: int) -> list[Detection]:
    """Detector outputs -> hands in frame pixels, best first.

    boxes (N, 4) normalised input coordinates, scores (N,). Keeps boxes scoring at least
    score_threshold with a non-zero area in the frame, applies NMS at nms_iou, and returns
    at most max_detections Detections.
    """
    scores = np.asarray(scores, dtype=np.float32).reshape(-1)
    candidates = np.flatnonzero(scores >= score_threshold)
    if candidates.size > PRE_NMS_TOP_K:
        top = np.argpartition(-scores[candidates], PRE_NMS_TOP_K - 1)[:PRE_NMS_TOP_K]
        candidates = candidates[top]
    frame_boxes = normalized_boxes_to_frame(np.asarray(boxes).reshape(-1, 4)[candidates], letterbox)
    valid = box_area(frame_boxes) > 0
    frame_boxes, kept_scores = frame_boxes[valid], scores[candidates][valid]
    keep = nms(frame_boxes, kept_scores, nms_iou, max_detections)
    return [Detection(frame_boxes[i].copy(), float(kept_scores[i])) for i in keep]


class HandDetector:
    """Finds hands in a frame with the detector network of ``session``.

    ``detect(frame)`` = ``postprocess(infer(preprocess(frame)))``; only ``infer`` touches
    the session.
    """

    def __init__(self, session: ModelSession, score_threshold: float = 0.5, nms_iou: float = 0.45,
                 max_detections: int = 2) -> None:
        if session.info.kind != "detector":
            raise ValueError(f"{session.info.path} is a {session.info.kind} model, not a detector")
        self.session = session
        self.score_threshold = score_threshold
        self.nms_iou = nms_iou
        self.max_detections = max_detections
        info = session.info
        self._letterbox = Letterboxer(*info.input_size, pad_value=info.letterbox_pad_value)
        self._to_tensor = TensorMaker(info)

    def preprocess(self, frame: np.ndarray) -> tuple[np.ndarray, Letterbox]:
        """HxWx3 uint8 BGR frame -> (1x3xHxW float32 input tensor, Letterbox geometry)."""
        canvas, letterbox = self._letterbox(frame)
        return self._to_tensor(canvas), letterbox

    def infer(self, tensor: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Input tensor -> (boxes (N, 4), scores (N,)) float32 as the network outputs them."""
        outputs = self.session.run(tensor)
        return outputs["boxes"][0], outputs["scores"][0]

    def postprocess(self, boxes: np.ndarray, scores: np.ndarray, letterbox: Letterbox) -> list[Detection]:
        """Network outputs -> Detections in frame pixels (see decode_detections)."""
        return decode_detections(boxes, scores, letterbox, self.score_threshold, self.nms_iou, self.max_detections)

    def detect(self, frame: np.ndarray) -> list[Detection]:
        """Hands in a frame (HxWx3 uint8 BGR; grayscale/BGRA converted), best score first."""
        frame, _ = as_bgr_frame(frame)
        tensor, letterbox = self.preprocess(frame)
        return self.postprocess(*self.infer(tensor), letterbox)
