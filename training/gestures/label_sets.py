"""The three gesture sets as labelled examples from the landmark cache (landmarks.py), each
image split by person or source so that held-out images never share a person (digits), an
original photo (ASL) or a source (commands) with training. docs/gestures.md says how.

    examples = build_examples("digits", Path("data/gestures/landmarks"))
    examples.features[examples.split == "test"]           # (M, FEATURE_SIZE)

- digits: ardamavi__Sign-Language-Digits-Dataset, label = folder (0-9). Its photos are
  numbered in the order they were taken, each student signing 0, 1, ... 9 in turn, so a
  student is a run of photo numbers whose digit never goes down (217 runs for the 218
  students the source names); every TEST_EVERY-th student is held out.
- asl: thesoorajsingh__Project-S, label = first letter of the file name. Roboflow's export
  split the original photos into train/, valid/ and test/ (train holds three augmented
  copies of each, of which the cache keeps the first); valid/ and test/ are held out, so
  no photo is on both sides.
- commands: every cached source, labelled by command_rule.py on the teacher's landmarks;
  COMMAND_TEST_SOURCES are held out whole.
"""

from __future__ import annotations

import re
import zlib
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from runtime.errors import InputError
from runtime.gesture_features import FEATURE_SIZE, hand_features
from runtime.keypoints import NUM_KEYPOINTS
from training.gestures.command_rule import COMMANDS, command_label
from training.gestures.landmarks import SourceLandmarks, load_cache, no_hand

DIGITS_SOURCE = "ardamavi__Sign-Language-Digits-Dataset"
ASL_SOURCE = "thesoorajsingh__Project-S"
DIGITS = tuple(str(d) for d in range(10))
LETTERS = tuple(chr(c) for c in range(ord("A"), ord("Z") + 1))
TEST_EVERY = 5
ASL_TEST_FOLDERS = ("valid", "test")
COMMAND_SOURCES = (DIGITS_SOURCE, ASL_SOURCE, "SubhiH__HandsDataset", "dwivedi1997__Hand-Gesture-YOLOv8",
                   "msebastien__YOLO_ObjectDetection", "ragadag621__hand-tracking-project-using-YOLOv5",
                   "18401172024__SignLanguageDetection1", "Abhikkumar619__Sign_language_detection")
COMMAND_TEST_SOURCES = ("SubhiH__HandsDataset", "18401172024__SignLanguageDetection1",
                        "Abhikkumar619__Sign_language_detection")
PIPELINES = ("teacher", "fasthand")
VALIDATION_STUDENTS = 1
"""digits: the training students whose number % TEST_EVERY is this are the validation part."""
ASL_VALIDATION_EVERY = 5
"""asl: the training photos whose name's CRC-32 % this is 0 are the validation part."""
COMMAND_VALIDATION_SOURCES = ("dwivedi1997__Hand-Gesture-YOLOv8", "msebastien__YOLO_ObjectDetection")
"""commands: the training sources that are the validation part."""


@dataclass
class GestureExamples:
    """Labelled hands of one set, one row per (image, pipeline) where that pipeline found a hand.

    classes: the class names; features: (M, FEATURE_SIZE) float32; labels: (M,) int64 index
    into classes; split: (M,) "train" or "test"; pipeline: (M,) "teacher" or "fasthand";
    image: (M,) "source/file"; group: (M,) the person, photo or source it belongs to;
    landmarks: (M, 21, 2) float32 the hand's frame pixels; handedness: (M,) "Left",
    "Right" or "" (unknown: the geometry decides); label_points: (M, 21, 2) float32 the
    teacher's hand the label was made from by the command rule (commands; NaN where the
    label comes from the file); missed: {pipeline: {"train": n, "test": n}} labelled
    images where it found no hand (FastHand counts only on sources it was run on:
    SourceLandmarks.fasthand_run).
    """

    gesture_set: str
    classes: tuple[str, ...]
    features: np.ndarray
    labels: np.ndarray
    split: np.ndarray
    pipeline: np.ndarray
    image: np.ndarray
    group: np.ndarray
    landmarks: np.ndarray
    handedness: np.ndarray
    label_points: np.ndarray
    missed: dict

    def subset(self, mask: np.ndarray) -> GestureExamples:
        """The rows where mask (M,) bool is True (missed counts kept)."""
        return replace(self, **{name: getattr(self, name)[mask] for name in ROW_FIELDS})

    def remade(self, rows: list[int], features: list, labels: list[int], landmarks: list,
               label_points: list) -> GestureExamples:
        """New rows made from these examples' rows (indices, one per new row, repeats
        allowed): their other fields, with the given features (FEATURE_SIZE,), labels,
        landmarks and label_points ((21, 2) each) of each new row."""
        return replace(self.subset(np.array(rows, dtype=np.int64)),
                       features=np.array(features, dtype=np.float32).reshape(-1, FEATURE_SIZE),
                       labels=np.array(labels, dtype=np.int64),
                       landmarks=np.array(landmarks, dtype=np.float32).reshape(-1, NUM_KEYPOINTS, 2),
                       label_points=np.array(label_points, dtype=np.float32).reshape(-1, NUM_KEYPOINTS, 2))


def is_validation(gesture_set: str, group: str) -> bool:
    """Whether a training group (GestureExamples.group) is in the validation part of its set."""
    if gesture_set == "digits":
        return int(group.removeprefix("student")) % TEST_EVERY == VALIDATION_STUDENTS
    if gesture_set == "asl":
        return zlib.crc32(group.encode()) % ASL_VALIDATION_EVERY == 0
    return group in COMMAND_VALIDATION_SOURCES


def joined(first: GestureExamples, second: GestureExamples) -> GestureExamples:
    """The rows of first, then those of second (the same set; first's missed counts)."""
    return replace(first, **{name: np.concatenate([getattr(first, name), getattr(second, name)])
                             for name in ROW_FIELDS})


ROW_FIELDS = ("features", "labels", "split", "pipeline", "image", "group", "landmarks", "handedness", "label_points")
"""The GestureExamples fields with one entry per row."""


@dataclass
class LabelledImage:
    """One labelled image of a cache: row index, class name, split and group."""

    row: int
    label: str
    split: str
    group: str


def digit_images(cache: SourceLandmarks) -> list[LabelledImage]:
    """The digit images: folder = digit, students from the photo numbers (module docstring)."""
    entries = []
    for row, file in enumerate(cache.files):
        digit = Path(str(file)).parent.name
        number = re.search(r"(\d+)", Path(str(file)).stem)
        if digit in DIGITS and number:
            entries.append((int(number.group(1)), int(digit), row))
    labelled, student, previous = [], -1, None
    for _, digit, row in sorted(entries):
        if previous is None or digit < previous:
            student += 1
        previous = digit
        split = "test" if student % TEST_EVERY == 0 else "train"
        labelled.append(LabelledImage(row, str(digit), split, f"student{student:03d}"))
    return labelled


def asl_images(cache: SourceLandmarks) -> list[LabelledImage]:
    """The letter images: first letter of the name, Roboflow's folders as the split (module docstring)."""
    labelled = []
    for row, file in enumerate(cache.files):
        path = Path(str(file))
        letter, original = path.name[:1].upper(), path.name.split("_")[0]
        if letter in LETTERS:
            split = "test" if path.parent.name in ASL_TEST_FOLDERS else "train"
            labelled.append(LabelledImage(row, letter, split, f"photo {original}"))
    return labelled


def command_images(cache: SourceLandmarks) -> list[LabelledImage]:
    """The images the command rule labels on the teacher's landmarks; split by source."""
    split = "test" if cache.source in COMMAND_TEST_SOURCES else "train"
    labelled = []
    for row in np.flatnonzero(np.isfinite(cache.teacher).all(axis=(1, 2))):
        label = command_label(cache.teacher[row], str(cache.teacher_handedness[row]) or None)
        if label is not None:
            labelled.append(LabelledImage(int(row), label, split, cache.source))
    return labelled


SETS = {"digits": (DIGITS, (DIGITS_SOURCE,), digit_images),
        "asl": (LETTERS, (ASL_SOURCE,), asl_images),
        "commands": (COMMANDS, COMMAND_SOURCES, command_images)}


def pipeline_hand(cache: SourceLandmarks, row: int, pipeline: str) -> tuple[np.ndarray, str | None] | None:
    """(landmarks, handedness) one pipeline found in one image, None when it found no hand
    (FastHand's models tell no handedness)."""
    if pipeline == "teacher":
        points, handedness = cache.teacher[row], str(cache.teacher_handedness[row]) or None
    else:
        points, handedness = cache.fasthand[row], None
    return (points, handedness) if np.isfinite(points[:, :2]).all() else None


def build_examples(gesture_set: str, cache_dir: Path, validation: bool = False) -> GestureExamples:
    """Every labelled hand of one set, from both pipelines (see GestureExamples). With
    validation, only the training split, its validation groups (is_validation) as "test":
    a split for choosing settings that never looks at the held-out test rows."""
    if gesture_set not in SETS:
        raise InputError(f"unknown gesture set {gesture_set!r}: use one of {', '.join(SETS)}")
    classes, sources, labeller = SETS[gesture_set]
    rows, missed = [], {p: {"train": 0, "test": 0} for p in PIPELINES}
    for source in sources:
        cache = load_cache(cache_dir, source)
        for item in labeller(cache):
            if validation:
                if item.split == "test":
                    continue
                item.split = "test" if is_validation(gesture_set, item.group) else "train"
            label_points = cache.teacher[item.row] if labeller is command_images else no_hand(2)
            for pipeline in PIPELINES:
                if pipeline == "fasthand" and not cache.fasthand_run:
                    continue
                found = pipeline_hand(cache, item.row, pipeline)
                if found is None:
                    missed[pipeline][item.split] += 1
                    continue
                rows.append((hand_features(*found), classes.index(item.label), item.split, pipeline,
                             f"{source}/{cache.files[item.row]}", item.group, found[0][:, :2], found[1] or "",
                             label_points))
    if not rows:
        raise InputError(f"no labelled hands for {gesture_set} in {cache_dir}; extract the landmarks first")
    columns = [np.array(column) for column in zip(*rows)]
    columns[0] = columns[0].astype(np.float32).reshape(-1, FEATURE_SIZE)
    columns[1] = columns[1].astype(np.int64)
    columns[6], columns[8] = columns[6].astype(np.float32), columns[8].astype(np.float32)
    return GestureExamples(gesture_set, classes, *columns, missed=missed)
