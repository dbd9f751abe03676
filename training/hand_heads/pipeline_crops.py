"""Presence crops cut by the pipeline itself: each detection of a sample, taken through the
landmark pass(es) a new detection gets (runtime/pipeline.py, refine on), cropped where the
last pass cropped it, and labelled by the box the pipeline reports for it.

These are the crops whose presence decides what the pipeline reports, and on which
training/calibrate.py chooses its thresholds: the detector's false detections on faces,
arms and rooms, and its true ones framed as the landmark passes frame them. The crops of
training/hand_heads/crops.py (jittered labelled boxes, slid-off boxes, random windows of
hand-free photos) contain few of them.

A detection is a hand (presence 1, with that hand's side) when its reported box overlaps a
labelled box by IoU >= MATCH_IOU (training/evaluation/full_pipeline.py: what the pipeline
evaluation and the calibration count as found), and no hand (presence 0) when it overlaps
every labelled box by IoU < MISS_IOU; in between, and on a hand the image's edges cut
(training/sample.py is_cut), it gives no crop.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from models.conventions import INPUT_SIZE
from runtime.errors import FastHandError, InputError
from runtime.hand_side import palm_facing_side
from runtime.model_info import DETECTOR_FILE, LANDMARKS_FILE
from runtime.pipeline import HandPipeline
from runtime.tracking import region_crop
from training import metrics
from training.calibrate import detection_pass
from training.evaluation.detections import labelled_boxes
from training.evaluation.full_pipeline import MATCH_IOU
from training.hand_heads.crops import UNKNOWN, CropLabel, crop_pixels, right_label
from training.sample import Sample, is_cut

DETECTION_FLOOR = 0.1
"""Least detector score of a detection that gives a crop (the calibrated thresholds lie near 0.2)."""
MAX_DETECTIONS = 5
"""Detections per image at most, best first (each costs two landmark passes and an encoding)."""
MISS_IOU = 0.1
"""A detection is no hand when its reported box overlaps every labelled box by less than this IoU."""
TRUNK_TOLERANCE = 1e-2
"""Largest heatmap difference between the exported landmarks file and the trunk in training."""


def open_pipeline(exports: Path, threads: int) -> HandPipeline:
    """FastHand's pipeline on the detector and landmarks files of an export folder, refining
    new detections, keeping up to MAX_DETECTIONS that score >= DETECTION_FLOOR; InputError
    when a file is missing or unusable."""
    paths = {name: exports / name for name in (DETECTOR_FILE, LANDMARKS_FILE)}
    missing = [str(path) for path in paths.values() if not path.is_file()]
    if missing:
        raise InputError(f"--exports {exports}: {', '.join(missing)} not found; export the detector and the "
                         "landmarks whose trunk the heads are trained on (python -m export --out DIR "
                         "--landmarks-weights WEIGHTS --detector-weights DETECTOR)")
    try:
        return HandPipeline(detector_path=paths[DETECTOR_FILE], landmarks_path=paths[LANDMARKS_FILE],
                            detection_threshold=DETECTION_FLOOR, max_hands=MAX_DETECTIONS, refine=True,
                            intra_op_threads=threads)
    except FastHandError as err:
        raise InputError(f"--exports {exports}: {err}") from None


def trunk_difference(pipeline: HandPipeline, heatmaps_of) -> float:
    """Largest absolute difference between the heatmaps of the pipeline's landmarks file and
    those of heatmaps_of (a function of a (3, 256, 256) uint8 RGB crop -> (21, H, H) float
    heatmaps), on the crop of a fixed noise image cut as crop_pixels cuts it: near 0 when
    both are the same trunk and crop alike."""
    image = np.random.default_rng(0).integers(0, 256, (INPUT_SIZE, INPUT_SIZE, 3), dtype=np.uint8)
    box = np.array([INPUT_SIZE / 4, INPUT_SIZE / 4, INPUT_SIZE * 3 / 4, INPUT_SIZE * 3 / 4], np.float32)
    tensor, _ = pipeline.estimator.preprocess(image, box)
    exported = pipeline.estimator.infer(tensor).heatmaps
    mine = np.asarray(heatmaps_of(crop_pixels(image, CropLabel(box, False, 0, UNKNOWN))), dtype=np.float64)
    if exported.shape != mine.shape:
        return float("inf")
    return float(np.abs(exported - mine).max())


def pipeline_crops(pipeline: HandPipeline, sample: Sample, rng: np.random.Generator,
                   mirror_share: float) -> list[CropLabel]:
    """The labelled crops of the pipeline's detections in one sample (module docstring), each
    mirrored with probability mirror_share."""
    image = sample.image
    size = image.shape[1], image.shape[0]
    truths = labelled_boxes(sample)
    labels = []
    for detection in pipeline.detector.detect(image)[:MAX_DETECTIONS]:
        track, found = detection_pass(pipeline, image, detection.box)
        reported = pipeline.hand(track, found, size).box
        overlaps = metrics.box_iou(reported, truths) if len(truths) else np.zeros(0)
        box, angle = region_crop(track.region)
        mirror = bool(rng.random() < mirror_share)
        if len(overlaps) and overlaps.max() >= MATCH_IOU:
            hand = sample.hands[int(np.argmax(overlaps))]
            if is_cut(hand, *size):
                continue
            labels.append(CropLabel(box, mirror, 1, right_label(hand.handedness, mirror),
                                    palm_facing_side(hand.keypoints, mirror), angle))
        elif not len(overlaps) or overlaps.max() < MISS_IOU:
            labels.append(CropLabel(box, mirror, 0, UNKNOWN, UNKNOWN, angle))
    return labels
