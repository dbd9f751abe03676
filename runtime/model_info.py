"""The metadata a FastHand ONNX file carries (docs/onnx_contract.md), parsed and validated.

``parse_model_info(metadata, path)`` turns the ``metadata_props`` string map into a
``ModelInfo``; ``check_tensors`` compares the graph's real inputs and outputs with the
contract. Both raise ``ModelFileError`` with a message naming the file and the key.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from runtime.errors import ModelFileError
from runtime.keypoints import KEYPOINT_NAMES

MODEL_KINDS = ("detector", "landmarks")
FILE_NAMES = {"detector": "fasthand_detector.onnx", "landmarks": "fasthand_landmarks.onnx"}
"""The file of each kind in an exports folder (what ``python -m export --out DIR`` writes)."""
DETECTOR_FILE, LANDMARKS_FILE = FILE_NAMES["detector"], FILE_NAMES["landmarks"]
INT8_SUFFIXES = {"cpu": "_int8", "tensorrt": "_int8_trt"}
"""The int8 (static QDQ) files ``python -m export --int8`` writes beside the float ones, by the
engine they are made for: onnxruntime's own kernels (uint8 activations; CPU and CUDA) and
TensorRT (symmetric int8 activations, which is all TensorRT accepts)."""
INT8_FILE_NAMES = {kind: name.replace(".onnx", f"{INT8_SUFFIXES['cpu']}.onnx") for kind, name in FILE_NAMES.items()}
TRT_INT8_FILE_NAMES = {kind: name.replace(".onnx", f"{INT8_SUFFIXES['tensorrt']}.onnx") for kind, name in FILE_NAMES.items()}


def int8_file_names(provider: str) -> dict[str, str]:
    """kind -> the int8 file that ``provider`` ("cpu", "cuda", "tensorrt") runs."""
    return TRT_INT8_FILE_NAMES if provider == "tensorrt" else INT8_FILE_NAMES


COLOR_ORDERS = ("RGB", "BGR")
LETTERBOX_ALIGNS = ("centre",)
OUTPUT_NAMES = {"detector": ("boxes", "scores"), "landmarks": ("heatmaps",)}
PRESENCE_OUTPUT = "presence"
SIDE_OUTPUTS = ("back", "handedness")
"""Optional landmarks outputs (files whose network has hand heads), 1x1 probabilities:
PRESENCE_OUTPUT and one of SIDE_OUTPUTS, "back" (the camera sees the back of the hand;
handedness follows with the landmarks: runtime/hand_side.py) or "handedness" (P(a right
hand), files before 2026-12-24)."""
HANDEDNESS_MIN_AGREEMENT = 0.9
"""Least held-out agreement with the teacher (the file's handedness_agreement) for which
FastHand reports its handedness output; below it a left/right label would mislead."""
LEGACY_BOX_MARGIN = 0.1
"""box_margin of landmark files exported before the key was written (the value they were trained with)."""
COMMON_KEYS = (
    "fasthand.kind", "fasthand.version", "input_name", "input_size", "layout",
    "color_order", "normalization", "output_layout", "training",
)
DETECTION_THRESHOLD = 0.5
"""Least detector score when neither the caller nor the detector file (score_threshold) gives
one; also the score_threshold the export writes for weights that were never calibrated."""
TRACKING_CONFIDENCE = 0.38
"""Least mean landmark confidence of a followed FastHand hand when neither the caller nor the
landmarks file (tracking_confidence) gives one (runtime/tracking.py says how it was chosen)."""
KIND_KEYS = {
    "detector": ("letterbox",),
    "landmarks": ("keypoint_names", "heatmap_size", "crop_scale", "heatmap_sigma"),
}


@dataclass(frozen=True)
class ModelInfo:
    """What a FastHand ONNX file says about itself.

    input_size and heatmap_size are (width, height). mean and std are per channel in
    ``color_order`` on 0..255 pixels. Kind-specific fields are None for the other kind.
    score_threshold (detector) and tracking_confidence (landmarks) are the calibrated
    operating points in [0, 1], None when the file has none (older exports). box_margin
    (landmarks): the growth of a hand's keypoint box on each side in training, which
    tracking uses for the next frame's box (LEGACY_BOX_MARGIN for files without it).
    side_output (landmarks): the SIDE_OUTPUTS name of a file with hand heads (None without
    them); hand_outputs: it has them (PRESENCE_OUTPUT and side_output), and its
    tracking_confidence is then a presence threshold. follow_confidence (landmarks): the
    calibrated least confidence that keeps a followed hand (a hysteresis below
    tracking_confidence, chosen on video); None: tracking_confidence. handedness_agreement (landmarks): the
    share of held-out hands on which the handedness the file gives agreed with the teacher
    (None when the file does not say).
    """

    path: str
    kind: str
    version: str
    input_name: str
    input_size: tuple[int, int]
    layout: str
    color_order: str
    mean: tuple[float, float, float]
    std: tuple[float, float, float]
    output_layout: dict[str, str]
    training: dict = field(default_factory=dict)
    weights_warning: str | None = None
    keypoint_names: tuple[str, ...] | None = None
    heatmap_size: tuple[int, int] | None = None
    crop_scale: float | None = None
    heatmap_sigma: float | None = None
    letterbox_align: str | None = None
    letterbox_pad_value: float | None = None
    score_threshold: float | None = None
    tracking_confidence: float | None = None
    follow_confidence: float | None = None
    box_margin: float | None = None
    side_output: str | None = None
    handedness_agreement: float | None = None

    @property
    def hand_outputs(self) -> bool:
        """True when the file has hand heads' outputs (presence and a side output)."""
        return self.side_output is not None

    @property
    def hand_output_names(self) -> tuple[str, ...]:
        """(PRESENCE_OUTPUT, side_output) for a file with hand heads, else ()."""
        return (PRESENCE_OUTPUT, self.side_output) if self.side_output is not None else ()

    @property
    def reports_handedness(self) -> bool:
        """True when the file gives handedness and it agreed with the teacher on at least
        HANDEDNESS_MIN_AGREEMENT of held-out hands."""
        return (self.hand_outputs and self.handedness_agreement is not None
                and self.handedness_agreement >= HANDEDNESS_MIN_AGREEMENT)

    @property
    def weights_are_random(self) -> bool:
        """True when the file says its weights were not trained."""
        return self.weights_warning is not None or self.training.get("weights") == "random"


def _fail(path: str, message: str) -> ModelFileError:
    return ModelFileError(f"{path}: {message}")


def _json(path: str, metadata: dict[str, str], key: str):
    try:
        return json.loads(metadata[key])
    except (json.JSONDecodeError, TypeError) as exc:
        raise _fail(path, f"metadata key {key!r} is not valid JSON ({metadata[key]!r}): {exc}") from None


def _size_pair(path: str, metadata: dict[str, str], key: str) -> tuple[int, int]:
    value = _json(path, metadata, key)
    if (not isinstance(value, list) or len(value) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in value)):
        raise _fail(path, f"metadata key {key!r} must be a JSON list of two positive integers, got {metadata[key]!r}")
    return int(value[0]), int(value[1])


def _positive_float(path: str, metadata: dict[str, str], key: str) -> float:
    try:
        value = float(metadata[key])
    except ValueError:
        raise _fail(path, f"metadata key {key!r} must be a number, got {metadata[key]!r}") from None
    if not value > 0:
        raise _fail(path, f"metadata key {key!r} must be positive, got {value}")
    return value


def _optional_unit_float(path: str, metadata: dict[str, str], key: str) -> float | None:
    """The number in [0, 1] under ``key``, or None when the key is absent."""
    if key not in metadata:
        return None
    try:
        value = float(metadata[key])
    except ValueError:
        raise _fail(path, f"metadata key {key!r} must be a number in [0, 1], got {metadata[key]!r}; "
                          "re-export the model with `make export`") from None
    if not 0.0 <= value <= 1.0:
        raise _fail(path, f"metadata key {key!r} must be in [0, 1], got {value}; "
                          "re-export the model with `make export`")
    return value


def _normalization(path: str, metadata: dict[str, str]) -> tuple[tuple[float, ...], tuple[float, ...]]:
    value = _json(path, metadata, "normalization")
    try:
        mean = tuple(float(v) for v in value["mean"])
        std = tuple(float(v) for v in value["std"])
    except (TypeError, KeyError, ValueError):
        raise _fail(path, "metadata key 'normalization' must be {\"mean\": [3 numbers], \"std\": [3 numbers]}, "
                          f"got {metadata['normalization']!r}") from None
    if len(mean) != 3 or len(std) != 3 or any(s == 0 for s in std):
        raise _fail(path, f"'normalization' needs 3 means and 3 non-zero stds, got {metadata['normalization']!r}")
    return mean, std


def _json_object(path: str, metadata: dict[str, str], key: str) -> dict:
    value = _json(path, metadata, key)
    if not isinstance(value, dict):
        raise _fail(path, f"metadata key {key!r} must be a JSON object, got {metadata[key]!r}")
    return value


def parse_model_info(metadata: dict[str, str], path: str, expected_kind: str | None = None) -> ModelInfo:
    """Validate a FastHand metadata map and return it as a ModelInfo.

    metadata: the ONNX ``metadata_props`` (str -> str). expected_kind: "detector",
    "landmarks" or None (accept either). Raises ModelFileError on any problem.
    """
    if "fasthand.kind" not in metadata:
        raise _fail(path, "not a FastHand model (no 'fasthand.kind' in its metadata); "
                          "export one with `make export` (python -m export --out exports)")
    kind = metadata["fasthand.kind"]
    if kind not in MODEL_KINDS:
        raise _fail(path, f"'fasthand.kind' is {kind!r}, expected one of {MODEL_KINDS}")
    if expected_kind is not None and kind != expected_kind:
        raise _fail(path, f"is a FastHand {kind} model, but a {expected_kind} model is needed here")
    missing = [k for k in COMMON_KEYS + KIND_KEYS[kind] if k not in metadata]
    if missing:
        raise _fail(path, f"metadata lacks {missing}; re-export it with `make export`")

    if metadata["layout"] != "NCHW":
        raise _fail(path, f"layout {metadata['layout']!r} is not supported (the runtime needs NCHW)")
    if metadata["color_order"] not in COLOR_ORDERS:
        raise _fail(path, f"color_order {metadata['color_order']!r} is not one of {COLOR_ORDERS}")
    training = _json_object(path, metadata, "training")
    if training.get("weights") not in ("trained", "random"):
        raise _fail(path, f"'training' must say \"weights\": \"trained\" or \"random\", got {metadata['training']!r}")
    mean, std = _normalization(path, metadata)
    output_layout = _json_object(path, metadata, "output_layout")
    missing_outputs = [name for name in OUTPUT_NAMES[kind] if name not in output_layout]
    if missing_outputs:
        raise _fail(path, f"'output_layout' does not describe outputs {missing_outputs}")

    fields: dict = dict(
        path=path, kind=kind, version=metadata["fasthand.version"], input_name=metadata["input_name"],
        input_size=_size_pair(path, metadata, "input_size"), layout=metadata["layout"],
        color_order=metadata["color_order"], mean=mean, std=std, output_layout=output_layout,
        training=training, weights_warning=metadata.get("weights_warning") or None,
    )
    if kind == "landmarks":
        fields.update(_landmark_fields(path, metadata, fields["input_size"]))
    else:
        fields.update(_letterbox_fields(path, metadata))
    return ModelInfo(**fields)


def _first_given(value: float | None, default: float) -> float:
    return default if value is None else value


def _landmark_fields(path: str, metadata: dict[str, str], input_size: tuple[int, int]) -> dict:
    names = _json(path, metadata, "keypoint_names")
    if names != list(KEYPOINT_NAMES):
        raise _fail(path, f"keypoint_names {names!r} differ from the runtime's order {list(KEYPOINT_NAMES)}")
    heatmap_size = _size_pair(path, metadata, "heatmap_size")
    if input_size[0] != input_size[1] or heatmap_size[0] != heatmap_size[1]:
        raise _fail(path, f"landmark input {input_size} and heatmaps {heatmap_size} must be square")
    return dict(
        keypoint_names=tuple(names), heatmap_size=heatmap_size,
        crop_scale=_positive_float(path, metadata, "crop_scale"),
        heatmap_sigma=_positive_float(path, metadata, "heatmap_sigma"),
        tracking_confidence=_optional_unit_float(path, metadata, "tracking_confidence"),
        follow_confidence=_optional_unit_float(path, metadata, "follow_confidence"),
        box_margin=_first_given(_optional_unit_float(path, metadata, "box_margin"), LEGACY_BOX_MARGIN),
        side_output=_side_output(_json_object(path, metadata, "output_layout")),
        handedness_agreement=_optional_unit_float(path, metadata, "handedness_agreement"),
    )


def _side_output(output_layout: dict) -> str | None:
    """The SIDE_OUTPUTS name a landmarks file's output_layout has beside PRESENCE_OUTPUT, or
    None for a file without hand heads."""
    if PRESENCE_OUTPUT not in output_layout:
        return None
    return next((name for name in SIDE_OUTPUTS if name in output_layout), None)


def _letterbox_fields(path: str, metadata: dict[str, str]) -> dict:
    letterbox = _json_object(path, metadata, "letterbox")
    align = letterbox.get("align")
    pad = letterbox.get("pad_value")
    if align not in LETTERBOX_ALIGNS or not isinstance(pad, (int, float)) or isinstance(pad, bool):
        raise _fail(path, f"'letterbox' must be {{\"align\": \"centre\", \"pad_value\": <number>}}, got {metadata['letterbox']!r}")
    return dict(letterbox_align=align, letterbox_pad_value=float(pad),
                score_threshold=_optional_unit_float(path, metadata, "score_threshold"))


def check_tensors(info: ModelInfo, inputs: list[tuple[str, list]], outputs: list[tuple[str, list]]) -> None:
    """Check the graph's tensors against the contract.

    inputs, outputs: (name, shape) of each graph tensor as onnxruntime reports them
    (dimensions may be ints or symbolic strings). Raises ModelFileError on a mismatch.
    """
    width, height = info.input_size
    if len(inputs) != 1 or inputs[0][0] != info.input_name:
        raise _fail(info.path, f"expected one input named {info.input_name!r}, the graph has {[n for n, _ in inputs]}")
    if list(inputs[0][1]) != [1, 3, height, width]:
        raise _fail(info.path, f"input shape {inputs[0][1]} is not [1, 3, {height}, {width}] as input_size says")
    names = [n for n, _ in outputs]
    for expected in OUTPUT_NAMES[info.kind] + info.hand_output_names:
        if expected not in names:
            raise _fail(info.path, f"the graph has no output {expected!r} (outputs: {names})")
    if info.kind == "landmarks":
        shape = dict(outputs)["heatmaps"]
        hw, hh = info.heatmap_size
        if list(shape) != [1, len(KEYPOINT_NAMES), hh, hw]:
            raise _fail(info.path, f"heatmaps shape {shape} is not [1, 21, {hh}, {hw}] as heatmap_size says")
        for name in info.hand_output_names:
            if list(dict(outputs)[name]) != [1, 1]:
                raise _fail(info.path, f"{name} shape {dict(outputs)[name]} is not [1, 1]")


def exported_files(flag: str, folder: str | os.PathLike | None) -> dict[str, Path]:
    """{"FLAG fasthand_detector.onnx": folder / that file, ... for both files} of an exports
    folder given as FLAG (e.g. --exports), as the inputs or outputs for
    runtime.output_paths.check_outputs; {} when folder is None or ""."""
    if not folder:
        return {}
    return {f"{flag} {name}": Path(folder) / name for name in FILE_NAMES.values()}
