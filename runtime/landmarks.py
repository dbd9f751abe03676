"""Landmark stage: square crop around a hand box -> landmark network -> 21 points in frame pixels.

Tensors (docs/onnx_contract.md): input ``image`` 1x3xSxS float32 (the crop, colour order
and normalisation from the metadata); output ``heatmaps`` 1x21xHxH float32, and in files
whose network has hand heads ``presence`` and a side output, ``back`` (or ``handedness`` in
older files), 1x1 float32. The crop is
the square of runtime/crop_framing.py ``region_from_box`` with the metadata's crop_scale,
warped to SxS with cv2.warpAffine; peaks are mapped heatmap -> crop -> frame with the
inverse of the same affine matrix.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from runtime.crop_framing import apply_affine, frame_to_crop_matrix, heatmap_to_crop, invert_affine, region_from_box
from runtime.frame_format import as_bgr_frame
from runtime.hand_side import right_from_back
from runtime.heatmaps import decode_heatmaps
from runtime.session import ModelSession
from runtime.tensors import TensorMaker


def crop_hand(frame: np.ndarray, box, crop_size: int, crop_scale: float, angle_deg: float = 0.0,
              out: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Square crop of a hand for the landmark network.

    frame: HxWx3 uint8; box: (x1, y1, x2, y2) frame pixels. Returns (crop
    crop_size x crop_size x 3 uint8, 2x3 float64 frame -> crop matrix). Parts of the
    region outside the frame are black. out: optional buffer for the crop.
    """
    region = region_from_box(box, scale=crop_scale, angle_deg=angle_deg)
    matrix = frame_to_crop_matrix(region, crop_size)
    crop = cv2.warpAffine(frame, matrix, (crop_size, crop_size), dst=out, flags=cv2.INTER_LINEAR,
                          borderMode=cv2.BORDER_CONSTANT, borderValue=(0, 0, 0))
    return crop, matrix


@dataclass(frozen=True)
class LandmarkOutputs:
    """The landmark network's outputs for one crop: heatmaps (21, H, H) float32; presence,
    P(a hand is in the crop), float or None for files without hand heads; and the side
    output of a file with them: back, P(the camera sees the back of the hand), or right,
    P(it is a right hand) (older files), the other None."""

    heatmaps: np.ndarray
    presence: float | None = None
    right: float | None = None
    back: float | None = None

    def right_probability(self, points: np.ndarray) -> float | None:
        """P(a right hand) given the hand's landmarks decoded from these heatmaps ((21, 2+)
        pixels), None when the file gives no side."""
        if self.back is not None:
            return right_from_back(points, self.back)
        return self.right


def region_confidence(outputs: LandmarkOutputs, points: np.ndarray) -> float:
    """What tracking compares with the landmarks file's tracking_confidence: the presence
    output where the file has it, else the mean of the 21 landmark confidences (points
    (21, 3), third column)."""
    return float(outputs.presence) if outputs.presence is not None else float(points[:, 2].mean())


def heatmap_points_to_frame(points: np.ndarray, matrix: np.ndarray, crop_size: int, heatmap_size: int) -> np.ndarray:
    """Heatmap coordinates (K, 2) -> frame pixels (K, 2) float64, given the frame -> crop matrix."""
    crop_points = heatmap_to_crop(points, crop_size, heatmap_size)
    return apply_affine(invert_affine(matrix), crop_points)


class LandmarkEstimator:
    """Estimates the 21 landmarks of a hand box with the landmark network of ``session``.

    ``estimate(frame, box)`` = ``postprocess(infer(preprocess(frame, box)))``; only
    ``infer`` touches the session. blur_sigma: smoothing before the sub-pixel fit
    (heatmap pixels); None = the metadata's heatmap_sigma, 0 = none.
    """

    def __init__(self, session: ModelSession, blur_sigma: float | None = None) -> None:
        if session.info.kind != "landmarks":
            raise ValueError(f"{session.info.path} is a {session.info.kind} model, not a landmark model")
        self.session = session
        info = session.info
        self.crop_size = info.input_size[0]
        self.heatmap_size = info.heatmap_size[0]
        self.crop_scale = info.crop_scale
        self.blur_sigma = info.heatmap_sigma if blur_sigma is None else blur_sigma
        self._crop = np.empty((self.crop_size, self.crop_size, 3), dtype=np.uint8)
        self._to_tensor = TensorMaker(info)

    def preprocess(self, frame: np.ndarray, box, angle_deg: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """HxWx3 uint8 BGR frame and hand box -> (1x3xSxS float32 tensor, 2x3 frame -> crop matrix)."""
        crop, matrix = crop_hand(frame, box, self.crop_size, self.crop_scale, angle_deg, out=self._crop)
        return self._to_tensor(crop), matrix

    def infer(self, tensor: np.ndarray) -> LandmarkOutputs:
        """Input tensor -> the network's LandmarkOutputs."""
        outputs = self.session.run(tensor)
        side = self.session.info.side_output
        if side is None:
            return LandmarkOutputs(outputs["heatmaps"][0])
        value = float(outputs[side].reshape(-1)[0])
        presence = float(outputs["presence"].reshape(-1)[0])
        if side == "back":
            return LandmarkOutputs(outputs["heatmaps"][0], presence, back=value)
        return LandmarkOutputs(outputs["heatmaps"][0], presence, right=value)

    def postprocess(self, outputs: LandmarkOutputs, matrix: np.ndarray) -> np.ndarray:
        """LandmarkOutputs and frame -> crop matrix -> (21, 3) float32 [x, y, confidence] in frame pixels."""
        peaks = decode_heatmaps(outputs.heatmaps, self.blur_sigma or None)
        points = heatmap_points_to_frame(peaks[:, :2], matrix, self.crop_size, self.heatmap_size)
        return np.column_stack([points, peaks[:, 2]]).astype(np.float32)

    def estimate(self, frame: np.ndarray, box, angle_deg: float = 0.0) -> np.ndarray:
        """(21, 3) float32 landmarks [x, y, confidence] of the hand in ``box`` (frame pixels)."""
        frame, _ = as_bgr_frame(frame)
        tensor, matrix = self.preprocess(frame, box, angle_deg)
        return self.postprocess(self.infer(tensor), matrix)
