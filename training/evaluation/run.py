"""The whole evaluation: EvalConfig in, report.json and the PCK curve out.

A landmark model runs on each labelled hand's ground-truth box; a detector runs on every
frame (AP over its boxes scoring >= DETECTION_FLOOR); with both, FastHand's runtime
pipeline also runs on every frame as on an unrelated still (full_pipeline). Several
datasets are concatenated, each sample counted once.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from tqdm import tqdm

from runtime.pipeline import HandPipeline
from training import metrics
from training.evaluation.data import data_entries, open_data, read_samples
from training.evaluation.detections import DETECTION_FLOOR, DetectionRecords, detector_report
from runtime.errors import InputError
from training.evaluation.full_pipeline import MATCH_IOU, open_hand_pipeline, pipeline_section, record_still
from training.evaluation.landmarks import KeypointRecords, landmark_report, scored_hands
from training.evaluation.model_files import ModelFiles, Models, model_entry, open_models
from runtime.json_report import json_safe, write_json
from training.evaluation.report import CURVE_NAME, REPORT_NAME, plot_pck_curve
from training.sample import Sample


@dataclass
class EvalConfig:
    """What to evaluate and how.

    models: the ONNX files. data: dataset specs. out: report folder. provider: onnxruntime
    provider ("cpu", "cuda", "tensorrt"). limit: evaluate only the first N samples of each
    dataset (0 = all). score_threshold: detector score at which recall and false positives
    are reported. max_detections: detections kept per frame for AP. pck_threshold: fraction
    of the box (community) or image (paper) side. match_iou: least box IoU of a pipeline
    hand with a labelled hand to be its match.
    """

    models: ModelFiles
    data: list[str] = field(default_factory=list)
    out: Path = Path("eval")
    provider: str = "cpu"
    limit: int = 0
    score_threshold: float = 0.5
    max_detections: int = 10
    pck_threshold: float = metrics.PAPER_SIGMA
    match_iou: float = MATCH_IOU


@dataclass
class Records:
    """Everything gathered: keypoints on ground-truth boxes, detections, and the pipeline's keypoints."""

    keypoints: KeypointRecords = field(default_factory=KeypointRecords)
    detections: DetectionRecords = field(default_factory=DetectionRecords)
    pipeline: KeypointRecords = field(default_factory=KeypointRecords)


def evaluate_sample(sample: Sample, models: Models, pipeline: HandPipeline | None, records: Records,
                    config: EvalConfig) -> None:
    """Run the models (and the pipeline, when given) on one sample and append what they found to the records."""
    size = sample.image.shape[1], sample.image.shape[0]
    hands = scored_hands(sample)
    if models.estimator is not None:
        for hand in hands:
            records.keypoints.add(models.estimator.estimate(sample.image, hand.box)[:, :2], hand, size)
    if models.detector is not None:
        records.detections.add(models.detector.detect(sample.image)[:config.max_detections], sample)
    if pipeline is not None:
        record_still(pipeline, sample.image, hands, records.pipeline, config.match_iou)


def prepare_out(folder: Path) -> None:
    """Create the report folder; InputError when it cannot be created."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create report folder {folder}: {exc.strerror or exc}") from None


def evaluate(config: EvalConfig) -> dict:
    """Run the evaluation described by ``config``; writes report.json and the curve; returns the report."""
    datasets = open_data(config.data, config.limit)
    models = open_models(config.models, config.provider, DETECTION_FLOOR, config.max_detections)
    both = models.estimator is not None and models.detector is not None
    pipeline = open_hand_pipeline(config.models, config.provider) if both else None
    prepare_out(config.out)
    records = Records()
    total = sum(d.count for d in datasets)
    with tqdm(total=total, desc="evaluate", unit="sample") as bar:
        for data in datasets:
            for sample in read_samples(data):
                evaluate_sample(sample, models, pipeline, records, config)
                bar.update()
    report = {"models": [model_entry(s) for s in models.sessions], "data": data_entries(datasets), "samples": total}
    if models.estimator is not None and not records.keypoints.pred and pipeline is None:
        raise InputError(f"{', '.join(config.data)}: no labelled hand to run the landmark model on")
    if models.estimator is not None and records.keypoints.pred:
        report["landmarks"] = landmark_report(records.keypoints, config.pck_threshold)
        untrained = " [RANDOM WEIGHTS]" if models.estimator.session.info.weights_are_random else ""
        plot_pck_curve(report["landmarks"]["pck_curve_px"],
                       f"{Path(config.models.landmarks).name}{untrained} on {', '.join(config.data)} "
                       f"({len(records.keypoints.pred)} hands)", config.out / CURVE_NAME)
        report["pck_curve_png"] = CURVE_NAME
    if models.detector is not None:
        report["detector"] = detector_report(records.detections, config.score_threshold)
    if pipeline is not None:
        report["pipeline"] = pipeline_section(records.pipeline, pipeline, config.match_iou, config.pck_threshold)
    report = json_safe(report)
    write_json(config.out / REPORT_NAME, report, str(config.out / REPORT_NAME))
    return report
