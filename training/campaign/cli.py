"""``python -m training.campaign``: train, judge, ship, calibrate, export, report, log.

    python -m training.campaign --minutes 120                 # both networks, 2 h
    python -m training.campaign --skip-training --run-dir runs/campaign   # judge a finished run
    make campaign MINUTES=120                                 # the same in the background, with a log

Exit codes: 0 done (whether or not anything was shipped), 1 a step failed (its log says
why; nothing after it ran), 2 bad input (missing data or weights, bad options).
"""

from __future__ import annotations

import argparse
import json
import shutil
import time
from dataclasses import asdict, fields
from pathlib import Path

from models.checkpoint import newest_weights, read_checkpoint
from runtime.errors import InputError, run_cli
from runtime.model_info import DETECTION_THRESHOLD
from training.calibrate import write_operating_points
from training.train_config import parse_config
from training.sheets import write_sheet
from training.campaign.card import append_row
from training.campaign.jobs import StepFailed, TrainingJob, run_step, run_until, training_figures
from training.campaign.pipeline_gate import (NOT_KEPT, REPLACED, calibrate_command, calibrated_f1, copy_aside,
                                             keeps_new_pair, put_back, set_aside)
from training.campaign.recipe import (NETWORKS, CampaignConfig, follow_command, hand_heads_command, missing_inputs,
                                      train_command, training_videos)
from training.campaign.report import measure, selection_score

SUMMARY_FILE = "campaign.json"


def shipped_weights(config: CampaignConfig) -> dict[str, Path]:
    """kind -> the newest shipped weights file of every network; InputError when one is missing."""
    found = {kind: newest_weights(kind, config.weights_dir) for kind in NETWORKS}
    missing = [kind for kind, path in found.items() if path is None]
    if missing:
        raise InputError(f"no shipped {' or '.join(missing)} weights in {config.weights_dir}: train them first "
                       "(make train-landmarks / make train-detector) and ship them with python -m training.ship")
    return found


def candidate_weights(run: Path, kind: str) -> Path | None:
    """The run's best-validation weights, else its last weights, else None."""
    for name in (f"{kind}-best.pt", f"{kind}.pt"):
        if (run / name).is_file():
            return run / name
    return None


def new_weights_path(config: CampaignConfig, kind: str) -> Path:
    """models/weights/<kind>-campaign-<date>[-<time>].pt, a name not yet taken."""
    day = time.strftime("%Y%m%d")
    path = config.weights_dir / f"{kind}-campaign-{day}.pt"
    return path if not path.exists() else config.weights_dir / f"{kind}-campaign-{day}-{time.strftime('%H%M%S')}.pt"


def has_hand_heads(weights: Path) -> bool:
    """Whether a landmarks weights file has the presence and handedness heads."""
    return bool(read_checkpoint(weights, mmap=True)["arch"].get("hand_heads"))


def trains_heads(kind: str, weights: Path) -> bool:
    """Whether the campaign trains hand heads with this network: landmark weights that have them."""
    return kind == "landmarks" and has_hand_heads(weights)


def retrain_hand_heads(config: CampaignConfig, weights: dict[str, Path], log: Path) -> None:
    """Train the hand heads of newly shipped landmark weights (weights["landmarks"]) again on
    their trunk (training.hand_heads), with the crops of the shipped detector's detections
    (the pair exported to RUN_DIR/hand_heads/exports first), and put the result in their
    place: after new landmarks the heads fine-tuning carried along belong to the old trunk,
    after a new detector the heads learnt the old detector's detections."""
    folder = config.run_dir / "hand_heads"
    export_pair(config, weights, log, folder / "exports")
    staged = folder / weights["landmarks"].name
    run_step("hand heads", hand_heads_command(config, weights["landmarks"], staged, folder / "exports"), log)
    staged.replace(weights["landmarks"])


def heads_copy_for_new_detector(config: CampaignConfig, landmarks: Path) -> Path:
    """A new landmarks file (new_weights_path) holding a copy of the shipped landmarks, whose
    hand heads are then refitted on the crops of a newly shipped detector's detections: the
    heads learn presence on the detections the pipeline will crop, so a new detector needs
    them refitted even when the trunk stays. Returns its path."""
    out = new_weights_path(config, "landmarks")
    shutil.copy2(landmarks, out)
    return out


def export_pair(config: CampaignConfig, weights: dict[str, Path], log: Path, out: Path | None = None) -> None:
    """Export the pair of weights to out (default: config.exports)."""
    run_step("export", [config.python, "-m", "export", "--out", str(out or config.exports),
                        "--landmarks-weights", str(weights["landmarks"]),
                        "--detector-weights", str(weights["detector"])], log)


def carry_operating_point(kind: str, old: Path, new: Path) -> None:
    """Copy meta["operating_point"] of the replaced ``kind`` weights into the new file (when
    it has one), so the new weights have thresholds even if calibration cannot run."""
    point = read_checkpoint(old, mmap=True).get("meta", {}).get("operating_point")
    if point:
        write_operating_points({kind: new}, {kind: point})


def calibrate_thresholds(config: CampaignConfig, weights: dict[str, Path], log: Path, say=print) -> bool:
    """Calibrate the exported pair on the selection set (report RUN_DIR/calibration.json),
    store the thresholds in both weights files and export again; False when the data cannot
    calibrate them (exit code 1, nothing written: the files keep the thresholds they hold)."""
    command = calibrate_command(config.python, config.exports, config.selection_specs(),
                                config.run_dir / "calibration.json", [weights["detector"], weights["landmarks"]])
    calibrated = True
    try:
        run_step("calibrate", command, log)
    except StepFailed as exc:
        calibrated = False
        say(f"[campaign] {exc}: the weights keep the thresholds they had")
    export_pair(config, weights, log)
    return calibrated


def calibrate_follow(config: CampaignConfig, weights: dict[str, Path], log: Path, say=print) -> bool:
    """Choose the follow confidence on the training sources' videos where the teacher's files
    are there (training.calibrate_follow), write it into the landmarks and export again;
    False when it was not chosen."""
    clips = training_videos(config)
    if not clips or not config.peer_models.is_dir():
        return False
    try:
        run_step("calibrate follow", follow_command(config, weights["landmarks"], clips), log)
    except StepFailed as exc:
        say(f"[campaign] {exc}: the landmarks keep the follow confidence they had")
        return False
    export_pair(config, weights, log)
    return True


def judge_pipeline(config: CampaignConfig, replaced: dict[str, Path], log: Path) -> dict:
    """training/campaign/pipeline_gate.py: calibrate the pair the new files replace (exported
    to RUN_DIR/replaced/exports; nothing written into it) as the new pair was, and compare the
    two F1s. Returns {"replaced_f1", "new_f1", "min_gain", "kept"}."""
    folder = config.run_dir / REPLACED / "exports"
    export_pair(config, replaced, log, folder)
    report = config.run_dir / "calibration_replaced.json"
    try:
        run_step("calibrate the replaced pair", calibrate_command(config.python, folder, config.selection_specs(),
                                                                  report), log)
    except StepFailed:
        report.unlink(missing_ok=True)
    new, old = calibrated_f1(config.run_dir / "calibration.json"), calibrated_f1(report)
    return {"replaced_f1": old, "new_f1": new, "min_gain": config.min_pipeline_gain,
            "kept": keeps_new_pair(new, old, config.min_pipeline_gain)}


def write_sheets(config: CampaignConfig, folder: Path, say=print) -> list[Path]:
    """Contact sheets of both networks' training inputs in the campaign's mix (training.sheets)."""
    written, weights = [], shipped_weights(config)
    for kind in config.networks:
        argv = train_command(kind, config, weights[kind], trains_heads(kind, weights[kind]))[3:]
        written.append(write_sheet(parse_config(argv), folder / f"train_{kind}.png"))
        say(f"[campaign] wrote {written[-1]}")
    return written


def run_campaign(config: CampaignConfig, say=print) -> dict:
    """One whole campaign (module docstring of training.campaign); returns its summary,
    also written to RUN_DIR/campaign.json and appended to the model card."""
    problems = missing_inputs(config)
    if problems:
        raise InputError("; ".join(problems))
    start_weights = shipped_weights(config)
    config.run_dir.mkdir(parents=True, exist_ok=True)
    log = config.run_dir / "steps.log"
    started = time.time()
    if not config.skip_training:
        jobs = []
        for kind in config.networks:
            weights = start_weights[kind]
            jobs.append(TrainingJob(kind, train_command(kind, config, weights, trains_heads(kind, weights)),
                                    config.run_dir / f"train_{kind}.log"))
        codes = run_until(jobs, started + config.minutes * 60.0, say)
        for kind, code in codes.items():
            if code != 0:
                say(f"[campaign] {kind}: training exited with code {code}; see {config.run_dir / f'train_{kind}.log'}")
    summary = {"date": time.strftime("%Y-%m-%d"), "config": json.loads(json.dumps(asdict(config), default=str)),
               "recipe": config.recipe(),
               "start_weights": {k: str(v) for k, v in start_weights.items()},
               "training": {}, "selection": {}, "shipped": []}
    replaced = {}
    for kind in config.networks:
        run = config.run_dir / kind
        candidate = candidate_weights(run, kind)
        summary["training"][kind] = training_figures(run)
        if candidate is None:
            say(f"[campaign] {kind}: no weights in {run}; nothing to judge")
            continue
        scores = {name: selection_score(config, kind, path, config.run_dir / "selection" / f"{kind}_{name}", log)
                  for name, path in (("shipped", start_weights[kind]), ("candidate", candidate))}
        better = scores["candidate"] > scores["shipped"] + config.min_gain
        summary["selection"][kind] = {"candidate": str(candidate), "shipped_score": scores["shipped"],
                                      "candidate_score": scores["candidate"], "improved": better}
        say(f"[campaign] {kind}: selection {scores['shipped']:.4f} (shipped) -> {scores['candidate']:.4f} "
            f"({candidate.name}): {'ship' if better else 'keep the shipped weights'}")
        if better:
            out = new_weights_path(config, kind)
            run_step(f"ship {kind}", [config.python, "-m", "training.ship", str(candidate), "--out", str(out),
                                      "--trained-on", config.trained_on, "--card", str(config.card)], log)
            carry_operating_point(kind, start_weights[kind], out)
            replaced[kind] = set_aside(start_weights[kind], config.run_dir / REPLACED)
            summary["shipped"].append(str(out))
            say(f"[campaign] {kind}: shipped {out}; {start_weights[kind].name} waits in {replaced[kind].parent} "
                "until the pipeline is judged")
    if "detector" in replaced and "landmarks" not in replaced and has_hand_heads(start_weights["landmarks"]):
        out = heads_copy_for_new_detector(config, start_weights["landmarks"])
        replaced["landmarks"] = set_aside(start_weights["landmarks"], config.run_dir / REPLACED)
        summary["shipped"].append(str(out))
        say(f"[campaign] landmarks: the hand heads are refitted on the new detector's detections in {out}; "
            f"{start_weights['landmarks'].name} waits in {replaced['landmarks'].parent} until the pipeline is judged")
    if summary["shipped"]:
        current = shipped_weights(config)
        untouched = {kind: copy_aside(current[kind], config.run_dir / REPLACED)
                     for kind in NETWORKS if kind not in replaced}  # calibration writes into them too
        if "landmarks" in replaced and has_hand_heads(replaced["landmarks"]):  # new trunk or new detector
            retrain_hand_heads(config, current, log)
        export_pair(config, current, log)
        calibrated = calibrate_thresholds(config, current, log, say)
        gate = summary["pipeline_gate"] = judge_pipeline(config, {**current, **replaced}, log)
        say(f"[campaign] calibrated pipeline F1 on the selection set: {gate['replaced_f1']} (replaced pair) -> "
            f"{gate['new_f1']} (new pair): {'keep the new pair' if gate['kept'] else 'put the replaced files back'}")
        if gate["kept"]:
            for path in [*replaced.values(), *untouched.values()]:
                path.unlink()
            followed = calibrate_follow(config, current, log, say)
            point = read_checkpoint(current["detector"], mmap=True)["meta"].get("operating_point", {})
            summary["calibration"] = {"calibrated": calibrated, "follow_calibrated": followed,
                                      "score_threshold": point.get("score_threshold")}
            threshold = summary["calibration"]["score_threshold"]
            summary["report"] = measure(config, DETECTION_THRESHOLD if threshold is None else threshold,
                                        config.run_dir / "report", log)
        else:
            put_back(replaced, current, start_weights, config.run_dir / NOT_KEPT)
            for kind, path in untouched.items():
                path.replace(start_weights[kind])
            export_pair(config, start_weights, log)
            summary["not_kept"], summary["shipped"] = summary["shipped"], []
    summary["minutes_total"] = (time.time() - started) / 60.0
    (config.run_dir / SUMMARY_FILE).write_text(json.dumps(summary, indent=2) + "\n")
    append_row(config.card, summary)
    say(f"[campaign] done: {config.run_dir / SUMMARY_FILE}; a row was appended to {config.card}")
    return summary


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m training.campaign", description=__doc__.splitlines()[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    defaults = CampaignConfig()
    parser.add_argument("--minutes", type=float, default=defaults.minutes, help="training time of each network")
    parser.add_argument("--networks", default=",".join(defaults.networks),
                        help="comma-separated networks to train (landmarks, detector)")
    parser.add_argument("--run-dir", type=Path, default=defaults.run_dir, help="the campaign's folder")
    parser.add_argument("--resume", action="store_true", help="continue the runs in --run-dir")
    parser.add_argument("--skip-training", action="store_true",
                        help="only judge, ship, calibrate and report the runs already in --run-dir")
    parser.add_argument("--max-steps", type=int, default=0, help="also stop each network after this many steps")
    parser.add_argument("--min-gain", type=float, default=defaults.min_gain,
                        help="ship only when the selection metric beats the shipped weights by more than this")
    parser.add_argument("--min-pipeline-gain", type=float, default=defaults.min_pipeline_gain,
                        help="keep a shipped pair only when its calibrated pipeline F1 on the selection set beats "
                             "the replaced pair's by more than this (training/campaign/pipeline_gate.py)")
    parser.add_argument("--lr-scale", type=float, default=defaults.lr_scale,
                        help="multiply both networks' learning rates (training/campaign/recipe.py) by this "
                             "(default: landmarks 0.33, detector 0.1, recipe.py LR_SCALES)")
    parser.add_argument("--synthetic-share", type=float, default=defaults.synthetic_share, metavar="S",
                        help="share of synthetic samples in both networks' mixes (default: landmarks 0.475, "
                             "detector 0, recipe.py SYNTHETIC_SHARES)")
    parser.add_argument("--fold-bn", action=argparse.BooleanOptionalAction, default=defaults.fold_bn,
                        help="fold BatchNorm into the convolutions while training (faster steps, statistics frozen)")
    parser.add_argument("--freeze-early", action=argparse.BooleanOptionalAction, default=defaults.freeze_early,
                        help="freeze each network's high-resolution front while training (faster steps, first "
                             "layers kept)")
    parser.add_argument("--source-power", type=float, default=defaults.source_power, metavar="P",
                        help="draw each whole teacher-labelled source in proportion to its size ** P "
                             "(0: equal shares, 1 or unset: in proportion to its size)")
    parser.add_argument("--balance-views", action="store_true", default=defaults.balance_views,
                        help="within each teacher-labelled source, draw images with the back of a hand in view "
                             "as often as the others")
    parser.add_argument("--rotations", type=float, default=defaults.rotations, metavar="P",
                        help="probability of a quarter, half or three-quarter turn of each detector input and "
                             "landmark crop, and of a pasted hand turned by up to +-180 degrees")
    parser.add_argument("--seed", type=int, default=None,
                        help="seed of the data stream and augmentation (default: a new one per campaign, "
                             "from the clock; campaign.json records it)")
    parser.add_argument("--threads", type=int, default=defaults.threads, help="torch threads per network")
    parser.add_argument("--workers", type=int, default=defaults.workers, help="data loader processes per network")
    paths = {"weights_dir": "shipped weights (read and replaced)", "card": "the model card (a row is appended)",
             "exports": "ONNX folder the pair is exported to", "distilled": "make distill's train / val / test",
             "backgrounds": "hand-free photos", "real_val": "human-labelled real hands (report only)",
             "held_out_videos": "videos never trained on (report only)",
             "peer_models": "the teacher's files, for the held-out videos"}
    for name, text in paths.items():
        parser.add_argument("--" + name.replace("_", "-"), type=Path, default=getattr(defaults, name), help=text)
    parser.add_argument("--trained-on", default=defaults.trained_on, help="the hardware, for the shipped files")
    parser.add_argument("--sheets", type=Path, metavar="DIR",
                        help="only write contact sheets of what each network trains on into DIR, then exit")
    return parser


def campaign_config(args: argparse.Namespace) -> CampaignConfig:
    """The CampaignConfig of parsed command-line arguments (--sheets is not a setting)."""
    values = vars(args).copy()
    values["networks"] = tuple(n.strip() for n in values["networks"].split(",") if n.strip())
    if values.get("seed") is None:
        values["seed"] = int(time.time()) % 1_000_000
    known = {f.name for f in fields(CampaignConfig)}
    return CampaignConfig(**{k: v for k, v in values.items() if k in known})


@run_cli
def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    config, sheets = campaign_config(args), args.sheets
    if config.minutes <= 0 and not config.skip_training:
        raise InputError("--minutes must be > 0 (or pass --skip-training)")
    if sheets is not None:
        write_sheets(config, sheets)
    else:
        run_campaign(config)
    return 0
