"""Stereo Hand Pose Tracking Benchmark (STB, Zhang et al. 2017), the SK (RealSense) colour images.

On-disk layout::

    ROOT/labels/B1Counting_SK.mat ... B6Random_SK.mat
    ROOT/images/B1Counting/SK_color_0.png ... SK_color_1499.png

Each ``*_SK.mat`` (MATLAB v5) holds ``handPara``, float 3 x 21 x N: the 21 joints of frame i
in millimetres, in the coordinates of the SK *depth* camera. The loader

1. moves them to the SK colour camera: p_colour = R^T (p_depth - T), with R the Rodrigues
   rotation of SK_ROTATION_VECTOR and T = SK_TRANSLATION_MM (the benchmark's calibration);
2. replaces the palm centre (STB's joint 0) by an extrapolated wrist, in 3D:
   wrist = palm + PALM_TO_WRIST * (palm - middle MCP), PALM_TO_WRIST = 1.2. The palm centre
   lies roughly midway between the wrist and the knuckles; 1.2 puts the wrist a little more
   than one palm-centre-to-knuckle length below it (the same extrapolation as
   "middle MCP + 2.2 (palm - middle MCP)" used in earlier STB loaders);
3. projects them with the SK colour intrinsics SK_COLOUR_K (640x480 images);
4. reorders STB's joints (0 palm, then pinky, ring, middle, index, thumb, each MCP -> tip)
   into FastHand's order (0 wrist, thumb ... pinky, each MCP/CMC -> tip).

STB has no occlusion labels: every keypoint is marked visible. The tracked hand is the
subject's left hand. ``keypoints_3d`` is filled in metres (colour camera coordinates).
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import scipy.io

from training.datasets.base import AnnotationError, HandDataset, keypoint_box, project, read_image, require_file
from training.sample import HandAnnotation, Sample

SK_COLOUR_K = np.array([[607.92271, 0.0, 314.78337], [0.0, 607.88192, 236.42484], [0.0, 0.0, 1.0]])
"""Intrinsics of the SK colour camera (pixels)."""
SK_ROTATION_VECTOR = np.array([0.00531, -0.01196, 0.00301])
"""Rodrigues vector of the SK depth -> colour rotation."""
SK_TRANSLATION_MM = np.array([-24.0381, -0.4563, -1.2326])
"""Translation of the SK depth -> colour transform (millimetres)."""
PALM_TO_WRIST = 1.2
"""wrist = palm + PALM_TO_WRIST * (palm - middle MCP); see the module docstring."""

STB_PALM, STB_MIDDLE_MCP = 0, 9
STB_TO_FASTHAND = np.array([0] + [1 + 4 * (4 - finger) + j for finger in range(5) for j in range(4)])
"""FastHand index k takes STB joint STB_TO_FASTHAND[k]."""

SEQUENCES = tuple(f"B{i}{kind}" for i in range(1, 7) for kind in ("Counting", "Random"))
SPLITS = {
    "train": tuple(s for s in SEQUENCES if not s.startswith("B1")),
    "test": ("B1Counting", "B1Random"),
    "all": SEQUENCES,
}
"""The usual split: B1 (both sequences) for testing, B2-B6 for training."""


def depth_to_colour(points_mm: np.ndarray) -> np.ndarray:
    """(N, 3) SK depth-camera points (mm) -> (N, 3) SK colour-camera points (mm)."""
    rotation, _ = cv2.Rodrigues(SK_ROTATION_VECTOR)
    return (np.asarray(points_mm, dtype=np.float64) - SK_TRANSLATION_MM) @ rotation


def palm_to_wrist(joints: np.ndarray) -> np.ndarray:
    """(21, 3) STB-ordered joints -> copy whose joint 0 is the extrapolated wrist."""
    out = np.array(joints, dtype=np.float64)
    palm, middle = out[STB_PALM].copy(), out[STB_MIDDLE_MCP]
    out[STB_PALM] = palm + PALM_TO_WRIST * (palm - middle)
    return out


class STBDataset(HandDataset):
    """STB SK colour frames of some sequences, one left hand each."""

    def __init__(self, root, sequences="all") -> None:
        self.root = Path(root)
        if isinstance(sequences, str):
            sequences = SPLITS[sequences] if sequences in SPLITS else tuple(sequences.split(","))
        unknown = [s for s in sequences if s not in SEQUENCES]
        if unknown:
            raise ValueError(f"unknown STB sequence(s) {unknown}; "
                             f"use a split {tuple(SPLITS)} or names from {SEQUENCES}")
        self.name = "stb:" + ",".join(sequences)
        self.frames: list[tuple[str, int]] = []
        per_sequence = []
        for sequence in sequences:
            joints = self._read_sequence(sequence)
            self.frames += [(sequence, i) for i in range(len(joints))]
            per_sequence.append(joints)
        self.joints_mm = np.concatenate(per_sequence) if per_sequence else np.zeros((0, 21, 3))

    def _read_sequence(self, sequence: str) -> np.ndarray:
        """(N, 21, 3) float64 STB-ordered joints of one sequence in colour-camera mm."""
        path = require_file(self.root / "labels" / f"{sequence}_SK.mat", "STB label file")
        try:
            mat = scipy.io.loadmat(str(path))
        except (ValueError, OSError, NotImplementedError) as exc:
            raise AnnotationError(path, "-", f"not a readable MATLAB v5 file ({exc})") from None
        if "handPara" not in mat:
            raise AnnotationError(path, "handPara", f"missing; found keys {[k for k in mat if not k.startswith('__')]}")
        para = np.asarray(mat["handPara"], dtype=np.float64)
        if para.ndim != 3 or para.shape[:2] != (3, 21):
            raise AnnotationError(path, "handPara", f"has shape {para.shape}, expected 3 x 21 x N")
        joints = para.transpose(2, 1, 0)
        return depth_to_colour(joints.reshape(-1, 3)).reshape(joints.shape)

    def __len__(self) -> int:
        return len(self.frames)

    def load(self, index: int) -> Sample:
        sequence, frame = self.frames[index]
        image = read_image(self.root / "images" / sequence / f"SK_color_{frame}.png")
        joints = palm_to_wrist(self.joints_mm[index])[STB_TO_FASTHAND]
        keypoints = project(joints, SK_COLOUR_K)
        visible = np.ones(21, dtype=bool)
        hand = HandAnnotation(
            keypoints=keypoints, visible=visible,
            box=keypoint_box(keypoints, visible, (image.shape[1], image.shape[0])),
            handedness="left", keypoints_3d=joints / 1000.0)
        return Sample(image=image, hands=[hand], source=f"stb:{sequence}/{frame}")
