"""Measuring weights for the campaign with the project's own evaluation commands.

Selection (``selection_score``): one network's weights file on the selection set, the
metric that decides shipping (recipe.SELECTION_METRIC). Report (``measure``): the
exported pair on every report set: landmark PCK on the labelled boxes, detector AP and
false positives at the calibrated threshold (training.evaluate; on the hand-free photos
also the full pipeline's frames with a false hand), and the full pipeline at that
threshold, misses counted as wrong (benchmarks/accuracy.py).
"""

from __future__ import annotations

import json
from pathlib import Path

from runtime.model_info import DETECTOR_FILE, LANDMARKS_FILE
from training.campaign.jobs import run_step
from training.campaign.recipe import SELECTION_METRIC, CampaignConfig

REPORT_FILE = "report.json"
ACCURACY_SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "accuracy.py"


def evaluate(config: CampaignConfig, flags: list[str], specs: list[str], out: Path, log: Path,
             score_threshold: float | None = None) -> dict:
    """``python -m training.evaluate FLAGS --data SPEC... --out OUT``; returns its report.json
    (figures pooled over the specs)."""
    command = [config.python, "-m", "training.evaluate", *flags, "--out", str(out)]
    for spec in specs:
        command += ["--data", spec]
    if score_threshold is not None:
        command += ["--score-threshold", f"{score_threshold:g}"]
    run_step(f"evaluate {' '.join(specs)}", command, log)
    return json.loads((out / REPORT_FILE).read_text())


def selection_score(config: CampaignConfig, kind: str, weights: Path, out: Path, log: Path) -> float:
    """The selection metric of one network's weights (.pt) on the selection set."""
    report = evaluate(config, [f"--{kind}", str(weights)], config.selection_specs(kind), out, log)
    section, key = SELECTION_METRIC[kind]
    return float(report[section][key])


def pipeline_figures(config: CampaignConfig, specs: dict[str, str], out: Path, log: Path) -> dict:
    """Full FastHand pipeline (calibrated threshold) on labelled report sets: name ->
    {"hands", "hands_found", "pck@0.2_box"} (benchmarks/accuracy.py)."""
    json_path = out / "accuracy.json"
    command = [config.python, str(ACCURACY_SCRIPT), "--models", "fasthand", "--exports", str(config.exports),
               "--json", str(json_path)]
    for spec in specs.values():
        command += ["--data", spec]
    run_step("full pipeline", command, log)
    labelled = json.loads(json_path.read_text())["labelled"]
    figures = {}
    for name, spec in specs.items():
        score = labelled[spec]["fasthand"]["pipeline"]
        figures[name] = {key: score[key] for key in ("hands", "hands_found", "pck@0.2_box")}
    return figures


def video_figures(config: CampaignConfig, out: Path, log: Path) -> dict:
    """Share of sampled frames of the held-out videos on which FastHand and the official MediaPipe
    each find a hand (benchmarks/accuracy.py --unlabelled, every 5th frame)."""
    json_path = out / "videos.json"
    run_step("held-out videos", [config.python, str(ACCURACY_SCRIPT), "--models", "fasthand,mediapipe",
                                 "--exports", str(config.exports), "--peer-models", str(config.peer_models),
                                 "--unlabelled", str(config.held_out_videos), "--video-step", "5",
                                 "--limit-per-source", "0", "--json", str(json_path)], log)
    pooled = json.loads(json_path.read_text())["unlabelled"]["all"]
    return {"frames": pooled["stills"], "fasthand_share_with_hand": pooled["fasthand"]["share_with_hand"],
            "mediapipe_share_with_hand": pooled["mediapipe"]["share_with_hand"]}


def measure(config: CampaignConfig, score_threshold: float, out: Path, log: Path) -> dict:
    """Every report figure of the exported pair in config.exports: set name -> figures."""
    specs = config.report_specs()
    landmarks = ["--landmarks", str(config.exports / LANDMARKS_FILE)]
    detector = ["--detector", str(config.exports / DETECTOR_FILE)]
    both = ["--exports", str(config.exports)]
    figures: dict[str, dict] = {}
    for name, spec in specs.items():
        flags = {"synthetic_crops": landmarks, "synthetic_frames": detector}.get(name, both)
        report = evaluate(config, flags, [spec], out / name, log, score_threshold)
        entry = {}
        if "landmarks" in report:
            entry["landmark_pck@0.2_box"] = report["landmarks"]["pck@0.2_box"]
            entry["landmark_epe_px"] = report["landmarks"]["epe_px"]
            entry["landmark_by_view"] = report["landmarks"]["by_view"]
        if "detector" in report:
            det = report["detector"]
            entry["detector_ap@0.5"] = det["ap@0.5"]
            entry["frames_with_false_positive"] = det[f"frames_with_false_positive@score{score_threshold:g}"]
        if name == "backgrounds_test" and "pipeline" in report:
            entry["pipeline_frames_with_false_hand"] = report["pipeline"]["frames_with_false_hand"]
        figures[name] = entry
    labelled = {name: spec for name, spec in specs.items() if name in ("real_val", "test")}
    if labelled:
        for name, pipeline in pipeline_figures(config, labelled, out, log).items():
            figures[name]["pipeline"] = pipeline
    if config.held_out_videos.is_dir() and config.peer_models.is_dir():
        figures["held_out_videos"] = video_figures(config, out, log)
    return figures
