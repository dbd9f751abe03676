"""YouTube 3D Hands (Kulon et al. 2020) turned into 2D keypoint crops, the FastHand paper's way.

On-disk layout::

    youtube_train.json / youtube_val.json / youtube_test.json
    IMAGE_ROOT/youtube/VIDEO_ID/video/frames/FRAME_ID.png    (frames extracted by the user)

The JSON holds ``images`` (``id``, ``name`` = path below IMAGE_ROOT, ``width``, ``height``)
and ``annotations`` (``vertices``: 778 x 3 MANO mesh vertices whose x, y are already pixels
of the frame, ``is_left``, ``image_id``, ``id``). Each annotation is one sample.

Joint-to-vertex groups (the user's JSON file, ``GROUPS``): each of the 21 keypoints is the
mean of a group of mesh vertices around it (x, y kept, z dropped). Two forms are accepted:

* a list of 21 lists of vertex indices, in FastHand's keypoint order; or
* an object mapping every FastHand keypoint name (runtime/keypoints.py KEYPOINT_NAMES:
  "wrist", "thumb_cmc", ..., "pinky_tip") to a list of vertex indices.

Indices are 0-based into the 778 MANO vertices; every group needs at least one.

Crops (``crop=True``, the default): centred on the box of the 21 keypoints, side
``scale`` (1.5) times its larger edge, the centre shifted at random by up to ``shift``
(0.1) of the side in x and y (deterministic per seed and index), resized to ``size`` (256)
with the pixel-centre convention of runtime/crop_framing.py. With ``crop=False`` the whole frame
is returned with the keypoints in frame pixels. All keypoints are marked visible.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from runtime.crop_framing import CropRegion, apply_affine, frame_to_crop_matrix
from runtime.keypoints import KEYPOINT_NAMES, NUM_KEYPOINTS
from training.datasets.base import (AnnotationError, HandDataset, keypoint_box, progress, read_image, read_json,
                                    require_dir, require_file)
from training.sample import HandAnnotation, Sample

MANO_VERTICES = 778


@dataclass(frozen=True)
class YouTubeCropConfig:
    """How samples are cut: crop side = scale * larger keypoint-box edge, centre jitter = shift * side."""

    crop: bool = True
    size: int = 256
    scale: float = 1.5
    shift: float = 0.1
    seed: int = 0


def read_vertex_groups(path) -> list[np.ndarray]:
    """21 1-D int64 arrays of vertex indices (FastHand order) from a groups JSON file (module docstring)."""
    path = require_file(path, "YouTube3D joint-to-vertex groups file")
    data = read_json(path)
    if isinstance(data, dict):
        missing = [name for name in KEYPOINT_NAMES if name not in data]
        if missing:
            raise AnnotationError(path, "-", f"missing groups for keypoints {missing}")
        data = [data[name] for name in KEYPOINT_NAMES]
    if not isinstance(data, list) or len(data) != NUM_KEYPOINTS:
        raise AnnotationError(path, "-", "expected a list of 21 vertex-index lists or an object keyed by keypoint name")
    groups = []
    for k, group in enumerate(data):
        try:
            indices = np.asarray(group, dtype=np.int64).reshape(-1)
        except (TypeError, ValueError):
            indices = np.zeros(0, dtype=np.int64)
        if indices.size == 0 or indices.min() < 0 or indices.max() >= MANO_VERTICES:
            raise AnnotationError(path, KEYPOINT_NAMES[k],
                                  f"needs a non-empty list of vertex indices in 0..{MANO_VERTICES - 1}, got {group!r}")
        groups.append(indices)
    return groups


def joints_from_vertices(vertices: np.ndarray, groups: list[np.ndarray]) -> np.ndarray:
    """(778, 3) vertices (x, y in pixels) -> (21, 2) float64 keypoints, each its group's mean x, y."""
    xy = np.asarray(vertices, dtype=np.float64)[:, :2]
    return np.stack([xy[g].mean(axis=0) for g in groups])


class YouTube3DDataset(HandDataset):
    """YouTube3D annotations as 2D hand samples (crops by default)."""

    def __init__(self, annotation_file, image_root, groups_file,
                 config: YouTubeCropConfig = YouTubeCropConfig()) -> None:
        self.annotation_file = require_file(annotation_file, "YouTube3D annotation file")
        self.image_root = require_dir(image_root, "YouTube3D image folder")
        self.groups = read_vertex_groups(groups_file)
        self.config = config
        self.name = f"youtube3d:{self.annotation_file.name}"
        data = read_json(self.annotation_file)
        if not isinstance(data, dict) or "images" not in data or "annotations" not in data:
            raise AnnotationError(self.annotation_file, "-", "expected a JSON object with 'images' and 'annotations'")
        names = {}
        for i, image in enumerate(data["images"]):
            if not isinstance(image, dict) or "id" not in image or "name" not in image:
                raise AnnotationError(self.annotation_file, f"images[{i}]", "needs 'id' and 'name'")
            names[image["id"]] = image["name"]
        self.records = []
        for i, ann in enumerate(progress(data["annotations"], f"reading {self.annotation_file.name}")):
            record = ann.get("id", f"annotations[{i}]")
            if ann.get("image_id") not in names:
                raise AnnotationError(self.annotation_file, record,
                                      f"image_id {ann.get('image_id')!r} is not in 'images'")
            try:
                vertices = np.asarray(ann["vertices"], dtype=np.float32)
            except (KeyError, TypeError, ValueError):
                vertices = np.zeros(0)
            if vertices.shape != (MANO_VERTICES, 3):
                raise AnnotationError(self.annotation_file, record,
                                      f"'vertices' must be {MANO_VERTICES} x 3, got shape {vertices.shape}")
            keypoints = joints_from_vertices(vertices, self.groups).astype(np.float32)
            handedness = "left" if ann.get("is_left") else "right"
            self.records.append((names[ann["image_id"]], keypoints, handedness))

    def __len__(self) -> int:
        return len(self.records)

    def crop_region(self, keypoints: np.ndarray, index: int) -> CropRegion:
        """The square crop of sample ``index``: keypoint-box centre + random shift, side scale * larger edge."""
        (x1, y1), (x2, y2) = keypoints.min(axis=0), keypoints.max(axis=0)
        side = self.config.scale * max(x2 - x1, y2 - y1, 1.0)
        rng = np.random.default_rng([self.config.seed, index])
        dx, dy = rng.uniform(-self.config.shift, self.config.shift, size=2) * side
        return CropRegion(float((x1 + x2) / 2 + dx), float((y1 + y2) / 2 + dy), float(side))

    def load(self, index: int) -> Sample:
        name, keypoints, handedness = self.records[index]
        image = read_image(self.image_root / name)
        if self.config.crop:
            matrix = frame_to_crop_matrix(self.crop_region(keypoints, index), self.config.size)
            image = cv2.warpAffine(image, matrix, (self.config.size, self.config.size), flags=cv2.INTER_LINEAR,
                                   borderMode=cv2.BORDER_CONSTANT, borderValue=(0, 0, 0))
            keypoints = apply_affine(matrix, keypoints)
        visible = np.ones(NUM_KEYPOINTS, dtype=bool)
        hand = HandAnnotation(keypoints=keypoints, visible=visible, handedness=handedness,
                              box=keypoint_box(keypoints, visible, (image.shape[1], image.shape[0])))
        return Sample(image=image, hands=[hand], source=f"{self.name}/{index}:{name}")

