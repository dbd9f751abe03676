"""Measure exported FastHand models on labelled data: ``python -m training.evaluate``.

    python -m training.evaluate --model exports/fasthand_landmarks.onnx --data labels:../shared/data/real_val
    python -m training.evaluate --models exports --data rhd:/data/RHD_published_v2:evaluation --out eval/rhd
    python -m training.evaluate --model runs/lm/landmarks.pt --data SPEC   (exported to a temp ONNX first)

Models run through the runtime (onnxruntime), so the ONNX file is what is measured. A
landmark model runs on each labelled hand's ground-truth box; a detector (``--model`` of
kind detector, ``--detector``, or ``--models DIR`` with both files) also runs on every
frame. ``--data`` takes dataset specs (training/datasets/registry.py); several are
concatenated, each sample counted once.

Writes OUT/report.json (the paper's SSE, root-relative EPE and PCK@0.2 normalised by the
image size; PCK@0.2 normalised by the ground-truth box; AUC of PCK over 0..30 px; EPE in
pixels; per-keypoint PCK; detector AP@0.5 and recall; sample counts) and OUT/pck_curve.png.
Exit codes: 0 done, 1 a checkpoint failed to export, 2 bad input (missing model, unknown or
empty dataset).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from runtime.detector import HandDetector
from runtime.errors import FastHandError
from runtime.keypoints import KEYPOINT_NAMES
from runtime.landmarks import LandmarkEstimator
from runtime.pipeline import DETECTOR_FILE, LANDMARKS_FILE
from runtime.session import PROVIDER_NAMES, ModelSession, SessionConfig
from training import metrics
from training.datasets import KINDS, open_dataset
from training.datasets.base import HandDataset

REPORT_NAME = "report.json"
CURVE_NAME = "pck_curve.png"
MISSED = 1e6
"""Predicted coordinate of every keypoint of a hand the detector missed: counts as wrong."""
DETECTION_FLOOR = 0.01
"""Least detector score kept when measuring AP (the curve needs low-scoring boxes too)."""


class BadInput(Exception):
    """An input the user has to fix (exit code 2)."""


class ExportFailed(Exception):
    """A checkpoint could not be exported to ONNX faithfully (exit code 1)."""


@dataclass
class EvalConfig:
    """What to evaluate and how.

    landmarks / detector: ONNX paths (either may be None, not both). data: dataset specs.
    out: report folder. provider: onnxruntime provider ("cpu", "cuda", "tensorrt").
    limit: evaluate only the first N samples of each dataset (0 = all). score_threshold:
    detector score at which recall is reported. max_detections: detections kept per frame
    for AP. pck_threshold: fraction of the box (community) or image (paper) side.
    """

    landmarks: Path | None = None
    detector: Path | None = None
    data: list[str] = field(default_factory=list)
    out: Path = Path("eval")
    provider: str = "cpu"
    limit: int = 0
    score_threshold: float = 0.5
    max_detections: int = 10
    pck_threshold: float = metrics.PAPER_SIGMA


@dataclass
class KeypointRecords:
    """Per-hand arrays gathered over a dataset: pred/gt (H, 21, 2), visible (H, 21), boxes (H, 4), sizes (H, 2)."""

    pred: list = field(default_factory=list)
    gt: list = field(default_factory=list)
    visible: list = field(default_factory=list)
    boxes: list = field(default_factory=list)
    sizes: list = field(default_factory=list)

    def add(self, pred: np.ndarray, hand, image_size: tuple[int, int]) -> None:
        """Append one hand: pred (21, 2) pixels, its HandAnnotation, the image's (width, height)."""
        self.pred.append(pred)
        self.gt.append(hand.keypoints)
        self.visible.append(hand.visible)
        self.boxes.append(hand.box)
        self.sizes.append(image_size)

    def arrays(self) -> tuple[np.ndarray, ...]:
        """(pred, gt, visible, boxes, sizes) as arrays (float64; visible bool)."""
        return tuple(np.asarray(getattr(self, name), dtype=np.float64 if name != "visible" else bool)
                     for name in ("pred", "gt", "visible", "boxes", "sizes"))


@dataclass
class DetectionRecords:
    """Per-frame detections (D, 5) [x1, y1, x2, y2, score] and ground-truth boxes (G, 4)."""

    detections: list = field(default_factory=list)
    truths: list = field(default_factory=list)


@dataclass
class Records:
    """Everything gathered: keypoints on ground-truth boxes, detections, and keypoints on detected boxes."""

    keypoints: KeypointRecords = field(default_factory=KeypointRecords)
    detections: DetectionRecords = field(default_factory=DetectionRecords)
    pipeline: KeypointRecords = field(default_factory=KeypointRecords)


@dataclass
class Models:
    """The runtime stages under test (either may be None) and their sessions."""

    estimator: LandmarkEstimator | None
    detector: HandDetector | None

    @property
    def sessions(self) -> list[ModelSession]:
        return [stage.session for stage in (self.estimator, self.detector) if stage is not None]


def export_checkpoint(path: Path, folder: Path) -> Path:
    """Export a fasthand-weights .pt file to an ONNX file in ``folder``; returns its path."""
    from export.exporter import FILE_NAMES, ExportSettings, export_all
    from export.parity import ParityError
    from models.checkpoint import CheckpointError, read_checkpoint

    try:
        kind = read_checkpoint(path)["kind"]
        if kind not in FILE_NAMES:
            raise BadInput(f"{path} holds weights of unknown kind {kind!r}")
        (report,) = export_all(ExportSettings(out=folder, weights={kind: path}, parity_count=1), kinds=(kind,))
    except CheckpointError as exc:
        raise BadInput(str(exc)) from None
    except ParityError as exc:
        raise ExportFailed(f"exporting {path} to ONNX failed: {exc}") from None
    return Path(report.path)


def onnx_kind(path: Path) -> str:
    """The fasthand.kind of an ONNX file (BadInput when missing or not a FastHand model)."""
    try:
        return ModelSession(path).info.kind
    except FastHandError as exc:
        raise BadInput(str(exc)) from None


def onnx_path(flag: str, path: Path, scratch: Path) -> Path:
    """The ONNX file for ``--flag path``: the file itself, or a .pt/.pth checkpoint exported
    into ``scratch``; BadInput when it is missing or of another type."""
    path = Path(path)
    if not path.is_file():
        raise BadInput(f"--{flag} {path} does not exist: run `make export`, pass a .pt checkpoint "
                       "or fix the path")
    if path.suffix not in (".onnx", ".pt", ".pth"):
        raise BadInput(f"--{flag} {path}: expected an exported .onnx file or a .pt checkpoint")
    return path if path.suffix == ".onnx" else export_checkpoint(path, scratch / flag)


def resolve_models(args: argparse.Namespace, scratch: Path) -> tuple[Path | None, Path | None]:
    """(landmark ONNX path, detector ONNX path) named by --model, --landmarks / --detector and
    --models (in that order of precedence: --models fills only the kinds still missing)."""
    found = {}
    if args.model is not None:
        model = onnx_path("model", args.model, scratch)
        found[onnx_kind(model)] = model
    for flag in ("landmarks", "detector"):
        path = getattr(args, flag)
        if path is None:
            continue
        if flag in found:
            raise BadInput(f"--model {args.model} and --{flag} {path} both name the {flag} model: pass one")
        found[flag] = onnx_path(flag, path, scratch)
    if args.models is not None:
        if not args.models.is_dir():
            raise BadInput(f"--models {args.models} is not a folder: run `make export` or pass the export folder")
        for flag, name in (("landmarks", LANDMARKS_FILE), ("detector", DETECTOR_FILE)):
            if flag not in found:
                found[flag] = onnx_path("models", args.models / name, scratch)
    if not found:
        raise BadInput("no model given: pass --model FILE, --landmarks/--detector FILE or --models DIR")
    return found.get("landmarks"), found.get("detector")


def open_data(specs: list[str], limit: int) -> list[tuple[str, HandDataset, int]]:
    """[(spec, dataset, samples to evaluate)]; BadInput for unknown, missing or empty data."""
    if not specs:
        raise BadInput("no dataset given: pass --data SPEC (e.g. labels:../shared/data/real_val)")
    opened = []
    for spec in specs:
        try:
            dataset = open_dataset(spec)
        except (ValueError, OSError) as exc:
            raise BadInput(f"--data {spec}: {exc}") from None
        if len(dataset) == 0:
            raise BadInput(f"--data {spec}: the dataset holds no samples; check the path and split")
        opened.append((spec, dataset, min(len(dataset), limit) if limit else len(dataset)))
    return opened


def read_samples(spec: str, dataset, count: int):
    """Samples 0 .. count - 1 of a dataset open_data opened; BadInput naming the spec and the
    index when one cannot be read."""
    for i in range(count):
        try:
            sample = dataset[i]
        except (ValueError, OSError) as exc:
            raise BadInput(f"--data {spec}: sample {i}: {exc}") from None
        yield sample


def matched_boxes(hands, found, score_threshold: float, iou_threshold: float = 0.5) -> list:
    """For each hand, the box (4,) of the unused detection scoring >= score_threshold that overlaps
    its ground-truth box most (IoU >= iou_threshold), or None when the detector missed it."""
    boxes = np.array([d.box for d in found if d.score >= score_threshold], dtype=np.float64).reshape(-1, 4)
    matches = metrics.greedy_match([h.box for h in hands], boxes, iou_threshold)
    return [None if m is None else boxes[m] for m in matches]


def detection_rows(found) -> np.ndarray:
    """Detections (runtime.detector.Detection list) as (N, 5) float64 x1, y1, x2, y2, score rows."""
    return np.array([[*d.box, d.score] for d in found], dtype=np.float64).reshape(-1, 5)


def labelled_boxes(sample) -> np.ndarray:
    """The boxes of every labelled hand of a sample, (M, 4) float64 x1, y1, x2, y2."""
    return np.array([h.box for h in sample.hands], dtype=np.float64).reshape(-1, 4)


def evaluate_sample(sample, models: Models, records: Records, config: EvalConfig) -> None:
    """Run the models on one sample and append what they found to the records."""
    size = sample.image.shape[1], sample.image.shape[0]
    hands = [hand for hand in sample.hands if hand.visible.any()]
    if models.estimator is not None:
        for hand in hands:
            records.keypoints.add(models.estimator.estimate(sample.image, hand.box)[:, :2], hand, size)
    if models.detector is None:
        return
    found = models.detector.detect(sample.image)[:config.max_detections]
    records.detections.detections.append(detection_rows(found))
    records.detections.truths.append(labelled_boxes(sample))
    if models.estimator is not None:
        for hand, box in zip(hands, matched_boxes(hands, found, config.score_threshold)):
            pred = np.full((21, 2), MISSED) if box is None else models.estimator.estimate(sample.image, box)[:, :2]
            records.pipeline.add(pred, hand, size)


def landmark_report(records: KeypointRecords, threshold: float) -> dict:
    """Keypoint metrics (training/metrics.py) of the gathered hands."""
    pred, gt, visible, boxes, sizes = records.arrays()
    thresholds = metrics.auc_thresholds()
    per_keypoint = metrics.per_keypoint_pck(pred, gt, visible, threshold, metrics.box_scale(boxes))
    return {
        "hands": int(len(pred)),
        "visible_keypoints": int(visible.sum()),
        "paper": {
            "sse": metrics.paper_sse(pred, gt, visible, sizes),
            "epe_root_relative": metrics.paper_epe(pred, gt, visible, sizes),
            f"pck@{threshold:g}": metrics.paper_pck(pred, gt, visible, sizes, threshold),
            "normalised_by": "max(image width, image height)",
        },
        f"pck@{threshold:g}_box": metrics.box_pck(pred, gt, visible, boxes, threshold),
        f"auc_pck_0_{metrics.AUC_MAX_PX:g}px": metrics.pck_auc(pred, gt, visible),
        "epe_px": metrics.epe_px(pred, gt, visible),
        f"per_keypoint_pck@{threshold:g}_box": dict(zip(KEYPOINT_NAMES, per_keypoint.tolist())),
        "pck_curve_px": {"thresholds": thresholds.tolist(),
                         "pck": metrics.pck_curve(pred, gt, visible, thresholds).tolist()},
    }


def detector_report(records: DetectionRecords, score_threshold: float) -> dict:
    """AP@0.5, recall and false positives (detections on no hand) at ``score_threshold``
    over the frames; on frames without hands (backgrounds:) only the false positives count."""
    wrong = metrics.false_positives(records.detections, records.truths, score_threshold)
    return {
        "frames": len(records.truths),
        "gt_boxes": int(sum(len(t) for t in records.truths)),
        "ap@0.5": metrics.average_precision(records.detections, records.truths, 0.5),
        f"recall@score{score_threshold:g}": metrics.recall_at(records.detections, records.truths, score_threshold),
        f"false_positives_per_frame@score{score_threshold:g}": float(wrong.mean()) if len(wrong) else None,
        f"frames_with_false_positive@score{score_threshold:g}": float((wrong > 0).mean()) if len(wrong) else None,
        "score_threshold": score_threshold,
        "ap_score_floor": DETECTION_FLOOR,
    }


def plot_pck_curve(curve: dict, title: str, path: Path) -> None:
    """PNG of PCK against the pixel threshold."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 4))
    ax.plot(curve["thresholds"], curve["pck"], "o-", lw=1.5, ms=3)
    ax.set_xlabel("threshold (px)")
    ax.set_ylabel("PCK")
    ax.set_ylim(0, 1)
    ax.set_xlim(0, max(curve["thresholds"]))
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def json_safe(value):
    """The value with NaN/inf floats replaced by None, so report.json is strict JSON."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value


def model_entry(session: ModelSession) -> dict:
    """What the report says about one model file."""
    info = session.info
    return {"path": info.path, "kind": info.kind, "provider": session.provider,
            "weights": info.training.get("weights"), "weights_warning": info.weights_warning}


def open_models(config: EvalConfig) -> Models:
    """Runtime stages for the configured ONNX files (BadInput when a file is unusable)."""
    session_config = SessionConfig(provider=config.provider)
    try:
        lm_session = ModelSession(config.landmarks, session_config, "landmarks") if config.landmarks else None
        det_session = ModelSession(config.detector, session_config, "detector") if config.detector else None
    except FastHandError as exc:
        raise BadInput(str(exc)) from None
    models = Models(LandmarkEstimator(lm_session) if lm_session else None,
                    HandDetector(det_session, DETECTION_FLOOR, max_detections=config.max_detections)
                    if det_session else None)
    for session in models.sessions:
        if session.info.weights_are_random:
            print(f"WARNING: {session.info.path}: {session.info.weights_warning or 'weights are random (untrained)'}",
                  file=sys.stderr)
    return models


def pipeline_report(records: Records, config: EvalConfig) -> dict:
    """Landmarks on the detector's boxes: hands found, and PCK counting missed hands as wrong."""
    pred, gt, visible, boxes, _ = records.pipeline.arrays()
    found = np.all(pred < MISSED, axis=(1, 2))
    return {
        "hands": int(len(pred)),
        "hands_found": int(found.sum()),
        "score_threshold": config.score_threshold,
        f"pck@{config.pck_threshold:g}_box": metrics.box_pck(pred, gt, visible, boxes, config.pck_threshold),
        "epe_px_found_hands": metrics.epe_px(pred[found], gt[found], visible[found]) if found.any() else None,
    }


def evaluate(config: EvalConfig) -> dict:
    """Run the evaluation described by ``config``; writes report.json and the curve; returns the report."""
    datasets = open_data(config.data, config.limit)
    models = open_models(config)
    try:
        config.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BadInput(f"cannot create report folder {config.out}: {exc.strerror or exc}") from None
    records = Records()
    total = sum(n for _, _, n in datasets)
    with tqdm(total=total, desc="evaluate", unit="sample") as bar:
        for spec, dataset, count in datasets:
            for sample in read_samples(spec, dataset, count):
                evaluate_sample(sample, models, records, config)
                bar.update()
    report = {
        "models": [model_entry(s) for s in models.sessions],
        "data": [{"spec": spec, "samples": count, "dataset_size": len(ds)} for spec, ds, count in datasets],
        "samples": total,
    }
    if models.estimator is not None:
        if not records.keypoints.pred:
            raise BadInput(f"{', '.join(config.data)}: no labelled hand to run the landmark model on")
        report["landmarks"] = landmark_report(records.keypoints, config.pck_threshold)
        untrained = " [RANDOM WEIGHTS]" if models.estimator.session.info.weights_are_random else ""
        plot_pck_curve(report["landmarks"]["pck_curve_px"],
                       f"{Path(config.landmarks).name}{untrained} on {', '.join(config.data)} "
                       f"({len(records.keypoints.pred)} hands)", config.out / CURVE_NAME)
        report["pck_curve_png"] = CURVE_NAME
    if models.detector is not None:
        report["detector"] = detector_report(records.detections, config.score_threshold)
    if models.estimator is not None and models.detector is not None:
        report["pipeline"] = pipeline_report(records, config)
    report = json_safe(report)
    (config.out / REPORT_NAME).write_text(json.dumps(report, indent=2) + "\n")
    return report


def summary(report: dict) -> dict:
    """The headline figures of a report (what the CLI prints)."""
    lines = {"samples": report["samples"]}
    if "landmarks" in report:
        lines["landmarks"] = {k: v for k, v in report["landmarks"].items()
                              if k == "paper" or not isinstance(v, (dict, list))}
    for section in ("detector", "pipeline"):
        if section in report:
            lines[section] = report[section]
    return lines


def spec_parser(prog: str, description: str) -> argparse.ArgumentParser:
    """An ArgumentParser whose help ends with the dataset spec grammar (for --data)."""
    return argparse.ArgumentParser(prog=prog, description=description,
                                   formatter_class=argparse.RawDescriptionHelpFormatter,
                                   epilog="dataset specs (training/datasets/registry.py):\n  "
                                   + "\n  ".join(usage for _, usage in KINDS.values()))


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = spec_parser("python -m training.evaluate", __doc__.splitlines()[0])
    parser.add_argument("--model", type=Path, help="an exported .onnx file (landmarks or detector) or a .pt checkpoint")
    parser.add_argument("--landmarks", type=Path, help="landmark model: exported .onnx file or .pt checkpoint")
    parser.add_argument("--detector", type=Path, help="detector model: exported .onnx file or .pt checkpoint")
    parser.add_argument("--models", type=Path, help=f"folder with {DETECTOR_FILE} and {LANDMARKS_FILE}")
    parser.add_argument("--data", action="append", default=[], metavar="SPEC", help="dataset spec (repeatable)")
    parser.add_argument("--out", type=Path, default=Path("eval"), help="report folder (default: eval)")
    parser.add_argument("--provider", default="cpu", choices=PROVIDER_NAMES, help="onnxruntime provider")
    parser.add_argument("--limit", type=int, default=0, help="evaluate the first N samples of each dataset (0 = all)")
    parser.add_argument("--score-threshold", type=float, default=0.5, help="detector score for the recall figure")
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        if args.limit < 0:
            raise BadInput("--limit must be >= 0")
        with tempfile.TemporaryDirectory(prefix="fasthand_eval_") as scratch:
            landmarks, detector = resolve_models(args, Path(scratch))
            config = EvalConfig(landmarks=landmarks, detector=detector, data=args.data, out=args.out,
                                provider=args.provider, limit=args.limit, score_threshold=args.score_threshold)
            report = evaluate(config)
    except BadInput as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except ExportFailed as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(json.dumps(summary(report), indent=2))
    print(f"wrote {args.out / REPORT_NAME}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
