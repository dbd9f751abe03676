"""Calibrate the operating points of exported FastHand models: ``python -m training.calibrate``.

    python -m training.calibrate --exports exports --data labels:data/distilled/val --json out/calibration.json
    python -m training.calibrate --exports exports --data SPEC \\
        --write-weights models/weights/detector-X.pt models/weights/landmarks-Y.pt

Both models run through the runtime (onnxruntime), opened by the evaluation library
(training/evaluation/). Two thresholds:

* score_threshold (detector): every frame's detections scoring >= DETECTION_FLOOR are
  matched to the labelled boxes at IoU 0.5 (training/metrics.py); the threshold kept is
  the one of highest F1 (precision, recall and F1 are reported there and at 0.5).
* tracking_confidence (landmarks): what tracking compares with it (the presence output of a
  file with hand heads, else the mean landmark confidence of the heatmap peaks) on each
  labelled hand's box (positives) and on negatives: the same box moved by SHIFT box sides
  left, right, up and down (a track that slid off the hand), kept when at least
  MIN_INSIDE of it lies in the image and it overlaps every labelled box by IoU <
  NEGATIVE_MAX_IOU. The threshold kept maximises Youden's J = TPR - FPR.
* For a landmarks file with hand heads the pipeline reports a new detection only when its
  crop's presence (that of the second landmark pass, as the pipeline refines new
  detections: runtime/pipeline.py DEFAULT_REFINE) reaches tracking_confidence too, so both
  thresholds are chosen together on what the pipeline reports (section "pipeline"): for
  each presence threshold of PRESENCE_GRID (and Youden's), of the detections the pipeline
  takes (a frame's first MAX_HANDS, the evaluation's, less those that repeat a better one's
  hand: runtime/tracking.py HandTracker.regions) those whose presence is below it are
  dropped and the score threshold of highest F1 is found, each detection
  matched to the labelled boxes by the box the pipeline reports for it (with refine, the
  region of its second pass) at the pipeline evaluation's MATCH_IOU
  (training/evaluation/full_pipeline.py); the pair of highest F1 (the lower presence
  threshold on ties: followed hands are then kept longer) is written. Youden's choice
  stays in the report, for comparison. With the pipeline's frame probe (runtime/pipeline.py
  frame_probe) each frame's probe hand is gathered too, and counted, at a pair of
  thresholds, on the frames where no detection reaches both (the frames where the pipeline
  reports no detected hand and probes) when its presence reaches the presence threshold.

A chosen threshold lies halfway between the score it keeps last and the next lower one.
--write-weights adds meta["operating_point"] to the weights files the models were exported
from (models.checkpoint, atomic); `make export` then writes it into the ONNX metadata
(docs/onnx_contract.md), and the runtime uses it as its default.
Exit codes: 0 done, 1 a threshold could not be calibrated (nothing written), 2 bad input.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field
from pathlib import Path

from runtime.errors import InputError, WorkFailed, interruptible_imports, run_cli

with interruptible_imports(__name__):
    import numpy as np
    from tqdm import tqdm

    from runtime import options
    from runtime.landmarks import region_confidence
    from runtime.model_info import DETECTION_THRESHOLD, DETECTOR_FILE, LANDMARKS_FILE, TRACKING_CONFIDENCE
    from runtime.pipeline import HandPipeline
    from runtime.tracking import Track
    from runtime.two_stage import RegionLandmarks
    from training import metrics
    from training.evaluation.data import EvalData, data_entries, open_data, read_samples, spec_parser
    from training.evaluation.detections import DETECTION_FLOOR, DetectionRecords, labelled_boxes
    from training.evaluation.full_pipeline import MATCH_IOU, MAX_HANDS
    from training.evaluation.landmarks import scored_hands
    from training.evaluation.model_files import ModelNames, Models, open_models, resolve_models
    from runtime.json_report import json_safe, write_json
    from training.sample import Sample

DETECTION_IOU = 0.5
"""Least IoU of a detection with a labelled box to be a true positive."""
SHIFT = 1.0
"""Negative boxes are the hand's box moved by this many box sides (its width or height)."""
MIN_INSIDE = 0.75
"""Least fraction of a negative box's area inside the image."""
NEGATIVE_MAX_IOU = 0.1
"""A negative box must overlap every labelled hand's box by less than this IoU."""
PERCENTILES = (5, 50, 95)
MAX_DETECTIONS = 10
"""Detections kept per frame (as training.evaluation.run.EvalConfig's default)."""
PRESENCE_GRID = tuple(round(0.05 * k, 2) for k in range(1, 20))
"""Presence thresholds tried by the pipeline calibration of files with hand heads (0.05 - 0.95)."""
WEIGHT_KINDS = ("detector", "landmarks")


class NotCalibrated(WorkFailed):
    """The data cannot calibrate a threshold (exit code 1, nothing written)."""


@dataclass
class CalibrateConfig:
    """What to calibrate on: models (folder with both exported files), data (dataset specs),
    limit (first N samples of each dataset, 0 = all), provider (onnxruntime provider),
    write_weights (weights files the models were exported from, to store the thresholds in)
    and json (where to write the report too, or None)."""

    models: Path
    data: list[str]
    limit: int = 0
    provider: str = "cpu"
    write_weights: list[Path] = field(default_factory=list)
    json: Path | None = None


@dataclass
class Gathered:
    """What the models gave on the data.

    frames: the detector's detections and the labelled boxes per frame; positives /
    negatives: the tracking signal on each hand's box / each negative box; presence and
    reported (files with hand heads only): per frame, (D,) float64 presence of each
    detection the pipeline takes (the first MAX_HANDS, less those that repeat a better one's
    hand: runtime/tracking.py HandTracker.regions) as the pipeline measures it, and (D, 5)
    float64 rows x1, y1, x2, y2, score of the box the pipeline reports for it with its
    detector score; probes (with the frame probe only, then for every frame): per frame,
    (5,) float64 x1, y1, x2, y2, presence of the frame probe's hand.
    """

    frames: DetectionRecords = field(default_factory=DetectionRecords)
    positives: list = field(default_factory=list)
    negatives: list = field(default_factory=list)
    presence: list = field(default_factory=list)
    reported: list = field(default_factory=list)
    probes: list = field(default_factory=list)


def _cut_threshold(values_desc: np.ndarray, index: int) -> float:
    """Threshold keeping values_desc[:index + 1] (sorted descending, distinct cut): halfway to the next value."""
    if index + 1 < len(values_desc):
        return float((values_desc[index] + values_desc[index + 1]) / 2)
    return float(values_desc[index])


@dataclass(frozen=True)
class ProbeHands:
    """The frame probe's hands that a presence threshold keeps: frame_best (P,) float64, the
    best detector score among the detections of each one's frame that reach the presence
    threshold (-inf without such; the pipeline probes the frame when it is below the score
    threshold), and hits (P,) bool, whether the hand matches a labelled box."""

    frame_best: np.ndarray
    hits: np.ndarray

    def counted(self, threshold: float) -> tuple[int, int]:
        """(hands reported, true positives) at a score threshold."""
        probed = self.frame_best < threshold
        return int(probed.sum()), int(self.hits[probed].sum())


NO_PROBE = ProbeHands(np.zeros(0), np.zeros(0, dtype=bool))


def detection_figures(scores, hits, total: int, threshold: float, probes: ProbeHands = NO_PROBE) -> dict:
    """Precision, recall and F1 of the detections scoring >= threshold and of the probe's
    hands then reported ("probe_hands" of the "detections").

    scores (D,) and hits (D,) bool as metrics.match_detections returns them (matching is
    done highest score first, so dropping low scores leaves the other matches unchanged);
    total: number of labelled boxes.
    """
    kept = np.asarray(scores, dtype=np.float64) >= threshold
    probed, probe_tp = probes.counted(threshold)
    reported = int(kept.sum()) + probed
    tp = int(np.asarray(hits, dtype=bool)[kept].sum()) + probe_tp
    precision = tp / reported if reported else float("nan")
    recall = tp / total if total else float("nan")
    f1 = 2 * tp / (reported + total) if reported or total else float("nan")
    return {"threshold": float(threshold), "precision": precision, "recall": recall, "f1": f1,
            "true_positives": tp, "detections": reported, "probe_hands": probed}


def best_f1_threshold(scores, hits, total: int, probes: ProbeHands = NO_PROBE) -> dict:
    """The score threshold of highest F1 (the highest such threshold on ties) and its
    figures, the probe's hands counted on the frames it leaves without a reported detection.

    Raises NotCalibrated when no detection is a true positive.
    """
    scores = np.asarray(scores, dtype=np.float64)
    hits = np.asarray(hits, dtype=bool)
    if not hits.any():
        raise NotCalibrated(f"no true positive among {len(scores)} detections of {total} labelled boxes "
                            f"(IoU >= {DETECTION_IOU}): the detector finds none of the hands, so no score "
                            "threshold can be calibrated")
    order = np.argsort(-scores, kind="stable")
    ranked, tp = scores[order], np.cumsum(hits[order])
    cuts = np.nonzero(np.append(ranked[:-1] > ranked[1:], True))[0]
    thresholds = np.array([_cut_threshold(ranked, int(c)) for c in cuts])
    probed = np.searchsorted(np.sort(probes.frame_best), thresholds, side="left")
    probe_tp = np.searchsorted(np.sort(probes.frame_best[probes.hits]), thresholds, side="left")
    f1 = 2 * (tp[cuts] + probe_tp) / (cuts + 1 + probed + total)
    return detection_figures(scores, hits, total, float(thresholds[int(np.argmax(f1))]), probes)


def rates_at(positives, negatives, threshold: float) -> dict:
    """TPR (positives >= threshold), FPR (negatives >= threshold) and Youden's J."""
    tpr = float(np.mean(np.asarray(positives) >= threshold))
    fpr = float(np.mean(np.asarray(negatives) >= threshold))
    return {"threshold": float(threshold), "tpr": tpr, "fpr": fpr, "youden_j": tpr - fpr}


def youden_threshold(positives, negatives) -> dict:
    """The threshold of highest Youden's J = TPR - FPR (the highest such threshold on ties).

    positives (P,), negatives (N,): scores; a value >= threshold counts as positive.
    Raises NotCalibrated when either set is empty.
    """
    pos, neg = np.sort(np.asarray(positives, dtype=np.float64)), np.sort(np.asarray(negatives, dtype=np.float64))
    if not len(pos) or not len(neg):
        raise NotCalibrated(f"{len(pos)} positive and {len(neg)} negative boxes: both are needed to calibrate "
                            "the tracking confidence (label hands whose shifted boxes stay in the image)")
    values = np.unique(np.concatenate([pos, neg]))[::-1]
    tpr = (len(pos) - np.searchsorted(pos, values, side="left")) / len(pos)
    fpr = (len(neg) - np.searchsorted(neg, values, side="left")) / len(neg)
    best = int(np.argmax(tpr - fpr))
    return rates_at(pos, neg, _cut_threshold(values, best))


def percentiles(values) -> dict:
    """{"p5", "p50", "p95", "count"} of values."""
    values = np.asarray(values, dtype=np.float64)
    return {**{f"p{p}": float(np.percentile(values, p)) if len(values) else None for p in PERCENTILES},
            "count": int(len(values))}


def inside_fraction(box, image_size: tuple[int, int]) -> float:
    """Fraction of box (4,) x1, y1, x2, y2 (pixel centres) inside an image of (width, height)."""
    x1, y1, x2, y2 = (float(v) for v in box)
    width, height = image_size
    inner_w = max(0.0, min(x2, width - 0.5) - max(x1, -0.5))
    inner_h = max(0.0, min(y2, height - 0.5) - max(y1, -0.5))
    area = (x2 - x1) * (y2 - y1)
    return inner_w * inner_h / area if area > 0 else 0.0


def negative_boxes(box, image_size: tuple[int, int], labelled) -> list[np.ndarray]:
    """The box (4,) moved by SHIFT of its width left/right and of its height up/down; only those
    at least MIN_INSIDE inside the image and overlapping every labelled box (M, 4) by IoU < NEGATIVE_MAX_IOU."""
    box = np.asarray(box, dtype=np.float64)
    dx, dy = SHIFT * (box[2] - box[0]), SHIFT * (box[3] - box[1])
    labelled = np.asarray(labelled, dtype=np.float64).reshape(-1, 4)
    kept = []
    for mx, my in ((-dx, 0.0), (dx, 0.0), (0.0, -dy), (0.0, dy)):
        moved = box + np.array([mx, my, mx, my])
        if inside_fraction(moved, image_size) < MIN_INSIDE:
            continue
        if len(labelled) and metrics.box_iou(moved, labelled).max() >= NEGATIVE_MAX_IOU:
            continue
        kept.append(moved)
    return kept


def tracking_signal(models: Models, image: np.ndarray, box) -> float:
    """What tracking compares with tracking_confidence for a hand in box (runtime/landmarks.py
    region_confidence: the presence output where the file has one, else the mean landmark
    confidence)."""
    estimator = models.estimator
    tensor, matrix = estimator.preprocess(image, box)
    outputs = estimator.infer(tensor)
    return region_confidence(outputs, estimator.postprocess(outputs, matrix))


def detection_pass(pipeline: HandPipeline, image: np.ndarray, box) -> tuple[Track, RegionLandmarks]:
    """(the track whose region the pipeline crops last, what it found there) for a new
    detection in box (4,) of a BGR image: its landmark pass, or the second pass where the
    pipeline refines new detections (runtime/two_stage.py TwoStagePipeline.refined)."""
    track, found = Track(None, box, 0.0), pipeline.region_landmarks(image, box)
    if pipeline.refine:
        track, found = pipeline.refined(image, track, found)
    return track, found


def reported_signal(pipeline: HandPipeline, frame_size: tuple[int, int],
                    passed: tuple[Track, RegionLandmarks]) -> tuple[float, np.ndarray]:
    """(what the pipeline compares with tracking_confidence, the (4,) box it reports) for a new
    hand of an image of (width, height) frame_size after its last landmark pass
    (detection_pass, or the frame probe's TwoStagePipeline.probe_pass)."""
    track, found = passed
    return found.confidence, pipeline.hand(track, found, frame_size).box


def gather_sample(sample: Sample, models: Models, gathered: Gathered, pipeline: HandPipeline | None) -> None:
    """Run both models on one sample and add what they gave (pipeline: FastHand's, on the
    same files, for the detections' presence and reported boxes; None for files without
    hand heads)."""
    image = sample.image
    size = image.shape[1], image.shape[0]
    truths = labelled_boxes(sample)
    found = models.detector.detect(image)[:MAX_DETECTIONS]
    gathered.frames.add(found, sample)
    if pipeline is not None:
        pipeline.tracker.reset()
        taken = pipeline.tracker.regions(found[:pipeline.max_hands])
        signals = [reported_signal(pipeline, size, detection_pass(pipeline, image, t.region)) for t in taken]
        gathered.presence.append(np.array([presence for presence, _ in signals], dtype=np.float64))
        gathered.reported.append(np.array([[*box, t.score] for (_, box), t in zip(signals, taken)],
                                          dtype=np.float64).reshape(-1, 5))
        probed = pipeline.probe_pass(image)
        if probed is not None:
            presence, box = reported_signal(pipeline, size, probed)
            gathered.probes.append(np.array([*box, presence], dtype=np.float64))
    for hand in scored_hands(sample):
        gathered.positives.append(tracking_signal(models, image, hand.box))
        gathered.negatives.extend(tracking_signal(models, image, box) for box in negative_boxes(hand.box, size, truths))


def gather(models: Models, datasets: list[EvalData]) -> Gathered:
    """Gathered over the datasets; InputError for an unreadable sample."""
    gathered = Gathered()
    pipeline = None
    if models.estimator.session.info.hand_outputs:
        landmarks = models.estimator.session
        pipeline = HandPipeline(detector_path=models.detector.session.path, landmarks_path=landmarks.path,
                                provider=landmarks.provider, max_hands=MAX_HANDS, intra_op_threads=landmarks.threads)
    with tqdm(total=sum(d.count for d in datasets), desc="calibrate", unit="sample") as bar:
        for data in datasets:
            for sample in read_samples(data):
                gather_sample(sample, models, gathered, pipeline)
                bar.update()
    return gathered


def score_section(gathered: Gathered, current: float | None) -> dict:
    """The detector's calibration (chosen threshold, figures there, at 0.5 and at the file's value)."""
    frames = gathered.frames
    scores, hits, total = metrics.match_detections(frames.detections, frames.truths, DETECTION_IOU)
    section = {"frames": len(frames.truths), "gt_boxes": total, "detections": int(len(scores)),
               "iou": DETECTION_IOU, "score_floor": DETECTION_FLOOR,
               "at_default": detection_figures(scores, hits, total, DETECTION_THRESHOLD),
               "ap@0.5": metrics.average_precision(frames.detections, frames.truths, DETECTION_IOU)}
    if current is not None:
        section["at_model_file_value"] = detection_figures(scores, hits, total, current)
    try:
        section["chosen"] = best_f1_threshold(scores, hits, total)
    except NotCalibrated as exc:
        section["error"] = str(exc)
    return section


def tracking_section(gathered: Gathered, current: float | None) -> dict:
    """The landmark model's calibration (chosen threshold, rates there and at the defaults, distributions)."""
    pos, neg = gathered.positives, gathered.negatives
    section = {"positives": percentiles(pos), "negatives": percentiles(neg), "shift_box_sides": SHIFT}
    if pos and neg:
        section["at_default"] = rates_at(pos, neg, TRACKING_CONFIDENCE)
        if current is not None:
            section["at_model_file_value"] = rates_at(pos, neg, current)
    try:
        section["chosen"] = youden_threshold(pos, neg)
    except NotCalibrated as exc:
        section["error"] = str(exc)
    return section


def probe_hands(gathered: Gathered, presence: float) -> ProbeHands:
    """The frame probe's hands whose presence reaches presence (NO_PROBE without probe), each
    matched to its frame's labelled boxes at MATCH_IOU."""
    if not gathered.probes:
        return NO_PROBE
    frames = gathered.frames
    kept = [f for f, probe in enumerate(gathered.probes) if probe[4] >= presence]
    sure = [gathered.reported[f][gathered.presence[f] >= presence, 4] for f in kept]
    best = np.array([scores.max() if len(scores) else -np.inf for scores in sure])
    hits = np.array([len(frames.truths[f]) > 0 and metrics.box_iou(gathered.probes[f][:4], frames.truths[f]).max()
                     >= MATCH_IOU for f in kept], dtype=bool)
    return ProbeHands(best.reshape(-1), hits)


def pipeline_section(gathered: Gathered, youden: float | None) -> dict:
    """Both thresholds chosen together on what the pipeline reports (module docstring): the
    chosen pair's {"score_threshold", "tracking_confidence", "precision", "recall", "f1",
    ...}, and the figures of every presence threshold tried ("tried"). Empty without
    presence (files without hand heads)."""
    if not gathered.presence:
        return {}
    frames = gathered.frames
    grid = sorted(set(PRESENCE_GRID) | ({round(youden, 4)} if youden is not None else set()))
    tried = []
    for presence in grid:
        kept = [rows[p >= presence] for rows, p in zip(gathered.reported, gathered.presence)]
        scores, hits, total = metrics.match_detections(kept, frames.truths, MATCH_IOU)
        try:
            figures = best_f1_threshold(scores, hits, total, probe_hands(gathered, presence))
        except NotCalibrated:
            continue
        tried.append({"tracking_confidence": float(presence), "score_threshold": figures.pop("threshold"), **figures})
    if not tried:
        return {"error": "no presence threshold leaves a true positive: the pipeline finds none of the hands"}
    best = max(tried, key=lambda t: (t["f1"], -t["tracking_confidence"]))
    return {"chosen": best, "tried": tried}


def operating_points(report: dict) -> dict[str, dict]:
    """kind -> meta["operating_point"] to write, from a complete report (NotCalibrated if a section failed)."""
    failed = [f"{key}: {report[key]['error']}" for key in ("score_threshold", "tracking_confidence", "pipeline")
              if "error" in report.get(key, {})]
    if failed:
        raise NotCalibrated("; ".join(failed))
    data = [entry["spec"] for entry in report["data"]]
    det, lm = report["score_threshold"], report["tracking_confidence"]
    joint = report.get("pipeline", {}).get("chosen")
    if joint is not None:
        figures = {k: joint[k] for k in ("precision", "recall", "f1", "true_positives", "detections")}
        return {
            "detector": {"score_threshold": joint["score_threshold"],
                         "calibrated_on": {"data": data, "frames": det["frames"], "gt_boxes": det["gt_boxes"],
                                           "iou": MATCH_IOU, "rule": "pipeline F1 with presence", **figures}},
            "landmarks": {"tracking_confidence": joint["tracking_confidence"],
                          "calibrated_on": {"data": data, "frames": det["frames"], "gt_boxes": det["gt_boxes"],
                                            "rule": "pipeline F1 with the detector's score", **figures,
                                            "youden_threshold": lm["chosen"]["threshold"]}},
        }
    return {
        "detector": {"score_threshold": det["chosen"]["threshold"],
                     "calibrated_on": {"data": data, "frames": det["frames"], "gt_boxes": det["gt_boxes"],
                                       "detections": det["detections"], "iou": DETECTION_IOU,
                                       "precision": det["chosen"]["precision"], "recall": det["chosen"]["recall"],
                                       "f1": det["chosen"]["f1"]}},
        "landmarks": {"tracking_confidence": lm["chosen"]["threshold"],
                      "calibrated_on": {"data": data, "positives": lm["positives"]["count"],
                                        "negatives": lm["negatives"]["count"], "shift_box_sides": SHIFT,
                                        "tpr": lm["chosen"]["tpr"], "fpr": lm["chosen"]["fpr"]}},
    }


def plan_writes(paths: list[Path], models: Models | None = None) -> dict[str, Path]:
    """kind -> weights file from --write-weights; InputError for unusable files or two of one kind.

    With models, warns when a file is not the checkpoint the ONNX file names in its metadata.
    """
    from models.checkpoint import CheckpointError, read_checkpoint

    planned: dict[str, Path] = {}
    for path in paths:
        try:
            kind = read_checkpoint(path, mmap=True)["kind"]
        except CheckpointError as exc:
            raise InputError(f"--write-weights: {exc}") from None
        if kind not in WEIGHT_KINDS:
            raise InputError(f"--write-weights {path}: holds {kind!r} weights; give detector and/or landmarks files")
        if kind in planned:
            raise InputError(f"--write-weights: {planned[kind]} and {path} both hold {kind} weights; give at most "
                           f"one detector and one landmarks file (those the --exports files were exported from)")
        planned[kind] = Path(path)
    if models is not None:
        for session in models.sessions:
            path = planned.get(session.info.kind)
            named = session.info.training.get("checkpoint")
            if path is not None and named != path.name:
                print(f"WARNING: {session.info.path} was exported from {named or 'random weights'}, "
                      f"not {path.name}: the threshold is written into weights it was not measured on",
                      file=sys.stderr)
    return planned


def write_operating_points(planned: dict[str, Path], points: dict[str, dict]) -> list[Path]:
    """Set the values of points[kind] in meta["operating_point"] of each planned weights file;
    its other values (the follow confidence training/calibrate_follow.py chose on video), the
    rest of meta and the weights stay as they are (float16 -> float32 -> float16 is exact).
    Every file is loaded before any is written; each write is atomic. Returns the written paths."""
    from models.checkpoint import CheckpointError, load_weights, save_weights

    loaded = {}
    for kind, path in planned.items():
        try:
            loaded[kind] = load_weights(path, expected_kind=kind)
        except CheckpointError as exc:
            raise InputError(f"--write-weights: {exc}") from None
    written = []
    for kind, (model, meta) in loaded.items():
        meta["operating_point"] = {**(meta.get("operating_point") or {}), **points[kind]}
        written.append(save_weights(planned[kind], model, kind, meta))
    return written


def calibrate(models: Models, datasets: list[EvalData]) -> dict:
    """Run the models over the data; returns the report (see the module docstring)."""
    gathered = gather(models, datasets)
    tracking = tracking_section(gathered, models.estimator.session.info.tracking_confidence)
    return json_safe({
        "models": {s.info.kind: {"path": s.info.path, "checkpoint": s.info.training.get("checkpoint"),
                                 "weights": s.info.training.get("weights")} for s in models.sessions},
        "data": data_entries(datasets),
        "samples": len(gathered.frames.truths),
        "score_threshold": score_section(gathered, models.detector.session.info.score_threshold),
        "tracking_confidence": tracking,
        "pipeline": pipeline_section(gathered, tracking.get("chosen", {}).get("threshold")),
    })


def _fmt(value, digits: int = 3) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def summary_lines(report: dict) -> list[str]:
    """What the CLI prints."""
    det, lm = report["score_threshold"], report["tracking_confidence"]
    lines = [f"{report['samples']} frames, {det['gt_boxes']} labelled boxes, {det['detections']} detections "
             f"(score >= {DETECTION_FLOOR}), AP@0.5 {_fmt(det['ap@0.5'])}"]
    for label, figures in (("chosen", det.get("chosen")), ("at 0.5", det["at_default"])):
        if figures:
            lines.append(f"score_threshold {label:7s} {figures['threshold']:.4f}: precision {_fmt(figures['precision'])}"
                         f"  recall {_fmt(figures['recall'])}  F1 {_fmt(figures['f1'])}")
    lines.append("tracking confidence  " + "  ".join(
        f"{name} p5/p50/p95 {_fmt(d['p5'])}/{_fmt(d['p50'])}/{_fmt(d['p95'])} ({d['count']})"
        for name, d in (("positives", lm["positives"]), ("negatives", lm["negatives"]))))
    for label, rates in (("chosen", lm.get("chosen")), (f"at {TRACKING_CONFIDENCE:g}", lm.get("at_default"))):
        if rates:
            lines.append(f"tracking_confidence {label:7s} {rates['threshold']:.4f}: TPR {_fmt(rates['tpr'])}"
                         f"  FPR {_fmt(rates['fpr'])}  J {_fmt(rates['youden_j'])}")
    joint = report.get("pipeline", {}).get("chosen")
    if joint:
        lines.append(f"pipeline (presence gate) chosen: score_threshold {joint['score_threshold']:.4f}, "
                     f"tracking_confidence {joint['tracking_confidence']:.4f}: precision {_fmt(joint['precision'])}"
                     f"  recall {_fmt(joint['recall'])}  F1 {_fmt(joint['f1'])} (these two are written)")
    lines += [f"{key}: NOT CALIBRATED: {report[key]['error']}"
              for key in ("score_threshold", "tracking_confidence", "pipeline") if "error" in report.get(key, {})]
    return lines


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = spec_parser("python -m training.calibrate", __doc__.splitlines()[0])
    parser.add_argument("--exports", type=Path, required=True, help=f"folder with {DETECTOR_FILE} and {LANDMARKS_FILE}")
    parser.add_argument("--data", action="append", default=[], metavar="SPEC", help="labelled dataset spec (repeatable)")
    parser.add_argument("--write-weights", type=Path, nargs="+", default=[], metavar="PT",
                        help="weights files the --exports files were exported from: store the thresholds in their meta")
    parser.add_argument("--json", type=Path, default=None, help="also write the report here")
    parser.add_argument("--limit", type=int, default=0, help="first N samples of each dataset (0 = all)")
    options.add_provider(parser, fallback=False, fp16=False)
    return parser.parse_args(argv)


def run(config: CalibrateConfig) -> tuple[dict, dict[str, Path]]:
    """Check the inputs, calibrate and write config.json: (report, kind -> weights file to write).

    Raises InputError.
    """
    if config.limit < 0:
        raise InputError("--limit must be >= 0")
    plan_writes(config.write_weights)  # bad weights files fail before the long run
    datasets = open_data(config.data, config.limit)
    files = resolve_models(ModelNames(models=config.models), scratch=Path("."))  # a folder of ONNX files: no export
    models = open_models(files, config.provider, DETECTION_FLOOR, MAX_DETECTIONS)
    planned = plan_writes(config.write_weights, models)
    report = calibrate(models, datasets)
    if config.json:
        write_json(config.json, report, f"--json {config.json}")
    return report, planned


@run_cli
def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    report, planned = run(CalibrateConfig(models=args.exports, data=args.data, limit=args.limit,
                                          provider=args.provider, write_weights=args.write_weights, json=args.json))
    print("\n".join(summary_lines(report)))
    if args.json:
        print(f"wrote {args.json}", file=sys.stderr)
    try:
        points = operating_points(report)
    except NotCalibrated as exc:
        raise NotCalibrated(f"{exc}" + ("; no weights file was written" if args.write_weights else "")) from None
    for path in write_operating_points(planned, points):
        print(f"wrote the operating point into {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
