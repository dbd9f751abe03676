"""The ``metadata_props`` of the exported ONNX files, exactly as docs/onnx_contract.md lists.

All values are strings; JSON where the contract says so.
"""

from __future__ import annotations

import json
from importlib import metadata as importlib_metadata
from pathlib import Path

from models import conventions
from runtime.model_info import DETECTION_THRESHOLD, TRACKING_CONFIDENCE

REPO_ROOT = Path(__file__).resolve().parent.parent

RANDOM_WEIGHTS_WARNING = ("UNTRAINED MODEL: this {kind} network has random weights (no checkpoint "
                          "was found in models/weights/); its outputs are meaningless. Train one "
                          "and re-run `make export`, or pass --{kind}-weights PATH.")


def package_version() -> str:
    """Version of the installed fasthand package, else the version in pyproject.toml."""
    try:
        return importlib_metadata.version("fasthand")
    except importlib_metadata.PackageNotFoundError:
        import tomllib  # Python >= 3.11; only needed when the package is not installed

        with open(REPO_ROOT / "pyproject.toml", "rb") as handle:
            return tomllib.load(handle)["project"]["version"]


def training_entry(checkpoint: Path | None, meta: dict | None) -> dict:
    """The ``training`` object: weights trained/random, checkpoint file name, data, steps and
    the rest of the checkpoint's meta (metrics, command, ...; meta keys that clash with
    the first four are left out)."""
    if checkpoint is None:
        return {"weights": "random", "checkpoint": None, "data": None, "steps": 0}
    meta = dict(meta or {})
    entry = {"weights": "trained", "checkpoint": checkpoint.name,
             "data": meta.get("data"), "steps": meta.get("steps")}
    entry.update({key: value for key, value in meta.items() if key not in entry})
    return entry


def _common(kind: str, output_layout: dict, checkpoint: Path | None, meta: dict | None) -> dict[str, str]:
    """Keys both models carry."""
    props = {
        "fasthand.kind": kind,
        "fasthand.version": package_version(),
        "input_name": conventions.INPUT_NAME,
        "input_size": json.dumps([conventions.INPUT_SIZE, conventions.INPUT_SIZE]),
        "layout": "NCHW",
        "color_order": conventions.COLOR_ORDER,
        "normalization": json.dumps({"mean": list(conventions.PIXEL_MEAN), "std": list(conventions.PIXEL_STD)}),
        "output_layout": json.dumps(output_layout),
        "training": json.dumps(training_entry(checkpoint, meta), default=str),
    }
    if checkpoint is None:
        props["weights_warning"] = RANDOM_WEIGHTS_WARNING.format(kind=kind)
    return props


def training_heatmap_sigma(meta: dict | None) -> float:
    """The heatmap sigma the weights were trained with: ``meta["config"]["heatmap_sigma"]``
    as training/train.py records it, else models.conventions.HEATMAP_SIGMA (the default)."""
    sigma = ((meta or {}).get("config") or {}).get("heatmap_sigma")
    if isinstance(sigma, (int, float)) and not isinstance(sigma, bool) and sigma > 0:
        return float(sigma)
    return conventions.HEATMAP_SIGMA


def operating_point(meta: dict | None, key: str, default: float | None) -> float | None:
    """``meta["operating_point"][key]`` as training/calibrate.py writes it when it is a number
    in [0, 1], else ``default``."""
    point = (meta or {}).get("operating_point")
    value = point.get(key) if isinstance(point, dict) else None
    if isinstance(value, (int, float)) and not isinstance(value, bool) and 0.0 <= value <= 1.0:
        return float(value)
    return default


SIDE_OUTPUT_LAYOUTS = {
    "back": ("1x1 float32: probability that the camera sees the back of the hand, not its palm "
             "(sigmoid applied in-graph); with the landmarks' layout it gives the hand: a right hand "
             "when the palm-facing side of the landmarks is right and the palm is seen, or it is left and "
             "the back is seen (runtime/hand_side.py)"),
    "handedness": ("1x1 float32: probability that it is a right hand, the person's own hand in an "
                   "image that is not mirrored (sigmoid applied in-graph)"),
}
"""output_layout text of each side output (models/conventions.py SIDE_OUTPUTS)."""


def landmark_metadata(checkpoint: Path | None, meta: dict | None, side_output: str | None = None) -> dict[str, str]:
    """metadata_props of fasthand_landmarks.onnx; checkpoint None means random weights;
    side_output: the file also has the presence output and this side output (hand heads)."""
    size = conventions.HEATMAP_SIZE
    layout = {conventions.LANDMARK_OUTPUT: (
        f"1x{conventions.NUM_KEYPOINTS}x{size}x{size} float32: one heatmap per keypoint in "
        f"keypoint_names order; the peak is the landmark; heatmap pixel h maps to crop "
        f"coordinate h * {conventions.INPUT_SIZE // size} + {(conventions.INPUT_SIZE // size - 1) / 2} "
        f"(runtime/crop_framing.py heatmap_to_crop)")}
    if side_output is not None:
        agreement = (((meta or {}).get("hand_heads") or {}).get("val") or {}).get("handedness_agreement")
        layout[conventions.PRESENCE_OUTPUT] = "1x1 float32: probability that a hand is in the crop (sigmoid applied in-graph)"
        layout[side_output] = SIDE_OUTPUT_LAYOUTS[side_output]
    props = _common("landmarks", layout, checkpoint, meta)
    props.update({
        "keypoint_names": json.dumps(list(conventions.KEYPOINT_NAMES)),
        "heatmap_size": json.dumps([size, size]),
        "crop_scale": str(conventions.CROP_SCALE),
        "box_margin": str(conventions.BOX_MARGIN),
        "heatmap_sigma": str(training_heatmap_sigma(meta)),
        "tracking_confidence": str(operating_point(meta, "tracking_confidence", TRACKING_CONFIDENCE)),
    })
    if side_output is not None and isinstance(agreement, (int, float)) and 0.0 <= agreement <= 1.0:
        props["handedness_agreement"] = str(agreement)
    follow = operating_point(meta, "follow_confidence", None)
    if follow is not None:
        props["follow_confidence"] = str(follow)
    return props


def detector_metadata(num_boxes: int, checkpoint: Path | None, meta: dict | None) -> dict[str, str]:
    """metadata_props of fasthand_detector.onnx (num_boxes = N anchors)."""
    layout = {
        "boxes": (f"1x{num_boxes}x4 float32: x1, y1, x2, y2 normalised to [0, 1] of the "
                  f"{conventions.INPUT_SIZE}x{conventions.INPUT_SIZE} letterboxed input (0 = left/top edge, "
                  f"1 = right/bottom edge; pixel-centre coordinate = value * {conventions.INPUT_SIZE} - 0.5); "
                  f"anchors decoded in-graph; apply NMS in the runtime"),
        "scores": f"1x{num_boxes} float32: hand probability of each box (sigmoid applied in-graph)",
    }
    props = _common("detector", layout, checkpoint, meta)
    props["letterbox"] = json.dumps({"align": conventions.LETTERBOX_ALIGN,
                                     "pad_value": conventions.LETTERBOX_PAD_VALUE})
    props["score_threshold"] = str(operating_point(meta, "score_threshold", DETECTION_THRESHOLD))
    return props
