"""COCO-style keypoint JSON: COCO-WholeBody hands, OneHand10K and the other mmpose hand sets.

One JSON file ``{"images": [...], "annotations": [...]}``; ``images`` entries carry
``id`` and ``file_name`` (relative to the image folder given to the loader). Two kinds of
annotation are understood, per annotation:

* COCO-WholeBody (one person each): ``lefthand_kpts`` / ``righthand_kpts`` (63 numbers,
  21 x [x, y, v]), ``lefthand_box`` / ``righthand_box`` ([x, y, w, h]) and optionally
  ``lefthand_valid`` / ``righthand_valid``. A hand is kept when its ``*_valid`` flag is true
  (or, without the flag, when a keypoint is labelled).
* mmpose hand layout (OneHand10K, FreiHAND/RHD/Panoptic 2D in mmpose): ``keypoints``
  (63 numbers) and ``bbox`` ([x, y, w, h]); handedness is unknown.

Both use FastHand's keypoint order (wrist, thumb1-4, forefinger1-4, ...), so no reordering
is needed. COCO's v is 0 (not labelled), 1 (labelled, occluded) or 2 (labelled, visible);
a keypoint counts as visible here when v > 0, i.e. labelled, because that is what the
benchmarks score. Crowd annotations (``iscrowd``: 1) are skipped, and so are images
without any kept hand. Boxes with no area fall back to the keypoints' box.
"""

from __future__ import annotations

import numpy as np

from training.datasets.base import (AnnotationError, HandDataset, keypoint_box, progress, read_image, read_json,
                                    require_dir, require_file)
from training.sample import HandAnnotation, Sample

WHOLEBODY_SIDES = ("left", "right")


def _hand(path, record, kpts, bbox, handedness: str) -> HandAnnotation:
    """HandAnnotation from 63 COCO keypoint numbers and an [x, y, w, h] box."""
    try:
        triples = np.asarray(kpts, dtype=np.float32).reshape(21, 3)
    except (TypeError, ValueError):
        raise AnnotationError(path, record, "hand keypoints must be 63 numbers (21 x [x, y, v])") from None
    visible = triples[:, 2] > 0
    box = None
    if bbox is not None:
        try:
            x, y, w, h = (float(v) for v in bbox)
        except (TypeError, ValueError):
            raise AnnotationError(path, record, f"box must be [x, y, w, h], got {bbox!r}") from None
        if w > 0 and h > 0:
            box = np.array([x, y, x + w, y + h], dtype=np.float32)
    if box is None:
        box = keypoint_box(triples[:, :2], visible)
    return HandAnnotation(keypoints=triples[:, :2], visible=visible, box=box, handedness=handedness)


def hands_of_annotation(path, annotation: dict) -> list[HandAnnotation]:
    """The hands one COCO annotation holds (WholeBody: 0-2, mmpose layout: 0-1)."""
    record = annotation.get("id", "?")
    if "lefthand_kpts" in annotation or "righthand_kpts" in annotation:
        hands = []
        for side in WHOLEBODY_SIDES:
            kpts = annotation.get(f"{side}hand_kpts")
            if kpts is None:
                continue
            hand = _hand(path, record, kpts, annotation.get(f"{side}hand_box"), side)
            if annotation.get(f"{side}hand_valid", bool(hand.visible.any())):
                hands.append(hand)
        return hands
    if "keypoints" in annotation:
        kpts = annotation["keypoints"]
        if len(kpts) != 63:
            raise AnnotationError(path, record,
                                  f"'keypoints' has {len(kpts)} numbers, expected 63 (21 hand keypoints x 3)")
        hand = _hand(path, record, kpts, annotation.get("bbox"), "unknown")
        return [hand] if hand.visible.any() else []
    raise AnnotationError(path, record, "has neither 'keypoints' nor 'lefthand_kpts'/'righthand_kpts'")


class CocoHandDataset(HandDataset):
    """Images of a COCO-style keypoint file with all their hands."""

    def __init__(self, annotation_file, image_root) -> None:
        self.annotation_file = require_file(annotation_file, "COCO annotation file")
        self.image_root = require_dir(image_root, "COCO image folder")
        self.name = f"coco:{self.annotation_file.name}"
        data = read_json(self.annotation_file)
        if not isinstance(data, dict) or "images" not in data or "annotations" not in data:
            raise AnnotationError(self.annotation_file, "-", "expected a JSON object with 'images' and 'annotations'")
        files = {}
        for i, image in enumerate(data["images"]):
            if "id" not in image or "file_name" not in image:
                raise AnnotationError(self.annotation_file, f"images[{i}]", "needs 'id' and 'file_name'")
            files[image["id"]] = image["file_name"]
        hands: dict = {}
        for i, annotation in enumerate(progress(data["annotations"], f"reading {self.annotation_file.name}")):
            if annotation.get("iscrowd", 0):
                continue
            if annotation.get("image_id") not in files:
                raise AnnotationError(self.annotation_file, annotation.get("id", f"annotations[{i}]"),
                                      f"image_id {annotation.get('image_id')!r} is not in 'images'")
            found = hands_of_annotation(self.annotation_file, annotation)
            if found:
                hands.setdefault(annotation["image_id"], []).extend(found)
        self.entries = [(files[image_id], hands[image_id]) for image_id in files if image_id in hands]

    def __len__(self) -> int:
        return len(self.entries)

    def load(self, index: int) -> Sample:
        file_name, hands = self.entries[index]
        image = read_image(self.image_root / file_name)
        return Sample(image=image, hands=[_copy(h) for h in hands], source=f"{self.name}/{file_name}")


def _copy(hand: HandAnnotation) -> HandAnnotation:
    """A copy of a hand, so callers may edit a sample without touching the dataset."""
    return HandAnnotation(hand.keypoints.copy(), hand.visible.copy(), hand.box.copy(), hand.handedness)
