"""Landmark model of the peer backend: crop a hand region to 224x224, run, map back.

The model (hand_landmark_full.onnx) takes 1x3x224x224 RGB in [0, 1] and returns 63
values (21 landmarks x [x, y, z], x and y in crop pixels, landmarks in the standard
order of runtime/keypoints.py), a hand presence in [0, 1] and a handedness in [0, 1]
(checked on real images with onnxruntime; see runtime/peer/README.md).
"""

from __future__ import annotations

import cv2
import numpy as np

from runtime.errors import ModelFileError
from runtime.framing import apply_affine, invert_affine
from runtime.keypoints import NUM_KEYPOINTS
from runtime.peer.roi import HandRegion

LANDMARK_INPUT_SIZE = 224


def crop_region(frame: np.ndarray, region: HandRegion,
                size: int = LANDMARK_INPUT_SIZE) -> tuple[np.ndarray, np.ndarray]:
    """HxWx3 uint8 BGR frame -> (1x3xSxS float32 RGB in [0, 1], 2x3 frame -> crop matrix)."""
    matrix = region.crop_matrix(size)
    crop = cv2.warpAffine(frame, matrix, (size, size), flags=cv2.INTER_LINEAR, borderValue=(0, 0, 0))
    rgb = cv2.cvtColor(crop, cv2.COLOR_BGR2RGB)
    return (rgb.astype(np.float32) * (1.0 / 255.0)).transpose(2, 0, 1)[None], matrix


def landmarks_to_frame(values: np.ndarray, presence: float, matrix: np.ndarray) -> np.ndarray:
    """63 crop-pixel values and the presence -> (21, 3) float32 [x, y, presence] in frame pixels."""
    crop_points = np.asarray(values, dtype=np.float64).reshape(NUM_KEYPOINTS, 3)[:, :2]
    points = apply_affine(invert_affine(matrix), crop_points)
    return np.concatenate([points, np.full((NUM_KEYPOINTS, 1), presence)], axis=1).astype(np.float32)


class PeerLandmarkModel:
    """Runs hand_landmark_full.onnx: ``infer(tensor) -> (63 values, presence, handedness)``."""

    def __init__(self, session) -> None:
        self.session = session
        sizes = {name: int(np.prod(shape[1:])) for name, shape in session.output_shapes.items()}
        if sorted(sizes.values()) != [1, 1, 3 * NUM_KEYPOINTS]:
            raise ModelFileError(f"{session.path}: expected outputs of 63, 1 and 1 values, got {sizes}; "
                                 "fetch the right file with `python -m runtime.peer.fetch`")
        self._landmarks = next(name for name, size in sizes.items() if size > 1)
        self._presence, self._handedness = [name for name in sizes if name != self._landmarks]

    def infer(self, tensor: np.ndarray) -> tuple[np.ndarray, float, float]:
        """1x3x224x224 float32 -> ((63,) float32, presence, handedness)."""
        out = self.session.run(tensor)
        return out[self._landmarks].reshape(-1), float(out[self._presence].reshape(-1)[0]), \
            float(out[self._handedness].reshape(-1)[0])
