"""The on-disk dataset format of FastHand: a folder with ``images/`` and ``labels.json``.

``labels.json`` is a JSON list with one record per image, the layout of
/work/shared/data/real_val/labels.json::

    [{"image": "images/000000.jpg",            # path relative to the labels file's folder
      "width": 256, "height": 256,             # optional
      "hands": [{"keypoints": [[x, y, v], ... 21 rows],  # pixels; v = 1 visible, 0 not
                 "box": [x1, y1, x2, y2],                # pixels; the hand's outer edges (-0.5 = image's left/top edge)
                 "source": "synth:crops",                # where the hand came from
                 "handedness": "left",                   # optional: left / right / unknown
                 "keypoints_3d": [[X, Y, Z], ... 21 rows]  # optional: camera coords, metres
                }]}]

Any other key is kept out of the Sample but does no harm (real_val has
"human_labelled" and "label_kind"). Keypoints follow the project order
(runtime/keypoints.py) and the pixel-centre convention of runtime/crop_framing.py.
``info.json`` beside it says how the set was made (generator, kind, seed, count, config).
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from models.conventions import BOX_MARGIN
from runtime.boxes import hand_box
from training.sample import HANDEDNESS, HandAnnotation, Sample

LABELS_FILE = "labels.json"
INFO_FILE = "info.json"


@dataclass
class LabelRecord:
    """One labelled image as stored: absolute image path, image size (None when not
    stored) and its hands; ``load()`` reads the image into a Sample."""

    image_path: Path
    width: int | None
    height: int | None
    hands: list[HandAnnotation]
    source: str

    def load(self) -> Sample:
        """Read the image (H, W, 3 uint8 BGR) and return the Sample; raises
        FileNotFoundError naming the image when it cannot be read."""
        image = cv2.imread(str(self.image_path), cv2.IMREAD_COLOR)
        if image is None:
            raise FileNotFoundError(f"cannot read image {self.image_path}; is the dataset folder complete?")
        return Sample(image, self.hands, self.source)


def hand_to_json(hand: HandAnnotation, source: str) -> dict:
    """JSON-ready dict of one hand (keypoints as [x, y, visible] rows)."""
    kp = [[round(float(x), 3), round(float(y), 3), int(v)] for (x, y), v in zip(hand.keypoints, hand.visible)]
    out = {
        "keypoints": kp,
        "box": [round(float(v), 3) for v in hand.box],
        "source": source,
        "handedness": hand.handedness,
    }
    if hand.keypoints_3d is not None:
        out["keypoints_3d"] = [[round(float(v), 5) for v in row] for row in hand.keypoints_3d]
    return out


def write_labels(folder: str | Path, samples_with_image_paths: Iterable[tuple[Sample, str]], info: dict) -> Path:
    """Write ``labels.json`` and ``info.json`` into folder for images already saved there.

    samples_with_image_paths: (Sample, image path relative to folder) pairs; only the
    shape of each Sample's image is used (for width and height). info: what made the set. Returns the labels file path.
    """
    root = Path(folder)
    records = []
    for sample, rel in samples_with_image_paths:
        h, w = sample.image.shape[:2]
        records.append({
            "image": str(Path(rel).as_posix()),
            "width": int(w),
            "height": int(h),
            "hands": [hand_to_json(hand, sample.source) for hand in sample.hands],
        })
    path = root / LABELS_FILE
    path.write_text(json.dumps(records, separators=(",", ":")))
    (root / INFO_FILE).write_text(json.dumps(info, indent=2, default=str))
    return path


def _labels_path(folder_or_file: str | Path) -> Path:
    p = Path(folder_or_file)
    if p.is_dir():
        p = p / LABELS_FILE
    if not p.is_file():
        raise FileNotFoundError(f"no labels file at {p}; "
                                f"give a dataset folder holding {LABELS_FILE} or the file itself")
    return p


def _parse_hand(hand: object, where: str) -> HandAnnotation:
    if not isinstance(hand, dict):
        raise ValueError(f"{where}: a hand must be an object, got {type(hand).__name__}")
    try:
        kp = np.asarray(hand["keypoints"], dtype=np.float64)
    except (KeyError, TypeError, ValueError) as err:
        raise ValueError(f"{where}: 'keypoints' must be 21 rows of [x, y, visible] ({err})") from None
    if kp.shape != (21, 3):
        raise ValueError(f"{where}: 'keypoints' must be 21 rows of [x, y, visible], got shape {kp.shape}")
    if not np.isfinite(kp).all():
        rows = sorted({int(r) for r in np.argwhere(~np.isfinite(kp))[:, 0]})
        raise ValueError(f"{where}: 'keypoints' rows {rows} hold NaN or Infinity; fix or remove that hand")
    box = hand.get("box")
    if box is None:
        box = hand_box(kp[:, :2], BOX_MARGIN)
    try:
        box = np.asarray(box, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{where}: 'box' must be [x1, y1, x2, y2]") from None
    if box.shape != (4,):
        raise ValueError(f"{where}: 'box' must be [x1, y1, x2, y2], got shape {box.shape}")
    if not np.isfinite(box).all():
        raise ValueError(f"{where}: 'box' {box.tolist()} holds NaN or Infinity; fix it or leave 'box' out")
    handedness = hand.get("handedness", "unknown")
    if handedness not in HANDEDNESS:
        raise ValueError(f"{where}: 'handedness' must be one of {HANDEDNESS}, got {handedness!r}")
    k3 = hand.get("keypoints_3d")
    if k3 is not None:
        k3 = np.asarray(k3, dtype=np.float64)
        if k3.shape != (21, 3):
            raise ValueError(f"{where}: 'keypoints_3d' must be 21 rows of [X, Y, Z], got shape {k3.shape}")
    return HandAnnotation(kp[:, :2], kp[:, 2] > 0, box, handedness, k3)


def iter_records(folder_or_file: str | Path) -> Iterator[LabelRecord]:
    """Records of a labels file (or a folder holding labels.json), images not read.

    Raises ValueError naming the file and record index for a malformed record.
    """
    path = _labels_path(folder_or_file)
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: not valid JSON ({err})") from None
    if not isinstance(data, list):
        raise ValueError(f"{path}: expected a JSON list of records, got {type(data).__name__}")
    for i, rec in enumerate(data):
        where = f"{path} record {i}"
        if not isinstance(rec, dict) or not isinstance(rec.get("image"), str):
            raise ValueError(f"{where}: a record needs an 'image' path string")
        hands = rec.get("hands", [])
        if not isinstance(hands, list):
            raise ValueError(f"{where}: 'hands' must be a list")
        parsed = [_parse_hand(h, f"{where} hand {j}") for j, h in enumerate(hands)]
        source = next((h.get("source", "") for h in hands if isinstance(h, dict)), "")
        yield LabelRecord(path.parent / rec["image"], rec.get("width"), rec.get("height"), parsed, str(source))


def read_labels(folder_or_file: str | Path) -> list[Sample]:
    """All samples of a labels file or dataset folder, images loaded (H, W, 3 uint8 BGR)."""
    return [rec.load() for rec in iter_records(folder_or_file)]
