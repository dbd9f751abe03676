"""``python -m training.gestures``: cache landmarks, train, evaluate and measure flicker
(docs/gestures.md; the make targets gesture-landmarks, gesture-clips, gesture-models and
gesture-report run these).

    python -m training.gestures extract --source ../shared/data/real_unlabelled/ardamavi__Sign-Language-Digits-Dataset
    python -m training.gestures clips --clip ../shared/data/real_unlabelled/intel-iot-devkit__sample-videos/asl_gestures/yes.mkv
    python -m training.gestures train digits asl commands --out runtime/gesture_models
    python -m training.gestures evaluate digits asl commands --models runtime/gesture_models --out out/gestures
    python -m training.gestures flicker asl commands --models runtime/gesture_models --out out/gestures
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

from runtime.errors import run_cli
from runtime.gesture_model import GestureModel
from runtime.gestures import GESTURE_MODELS_DIR, GESTURE_SETS, gesture_model_path
from runtime.json_report import write_json
from runtime.pipeline_choice import make_pipeline
from training.gestures.clips import CLIPS_DIR, load_all_tracks, save_tracks, track_clip, tracks_path
from training.gestures.evaluate import evaluate_model, write_confusion_png
from training.gestures.flicker import flicker_table
from training.gestures.label_sets import build_examples
from training.gestures.landmarks import (LANDMARKS_DIR, LandmarkExtractor, add_fasthand, cache_path,
                                        distilled_stills, extract_source, fasthand_pipeline, save_cache,
                                        teacher_from_labels)
from training.gestures.train import TrainSettings, set_settings, train_gestures

CLIP_PIPELINES = ("fasthand", "mediapipe")
HOLDS = (1, 2, 3, 4, 5, 6, 8)


def hold_list(text: str) -> tuple[int, ...]:
    """argparse type: "1,3,5" -> (1, 3, 5), each at least 1."""
    try:
        holds = tuple(int(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: give whole numbers separated by commas, e.g. 1,3,5") from None
    if not holds or min(holds) < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: every hold length is at least 1")
    return holds


def add_extraction_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--exports", default="exports", help="FastHand's ONNX files (default exports)")
    parser.add_argument("--peer-models", default="peer_models", help="the teacher's files (default peer_models)")
    parser.add_argument("--overwrite", action="store_true", help="extract again what is cached already")


def add_commands(commands) -> None:
    extract = commands.add_parser("extract", help="cache both pipelines' hands on every still of some sources")
    extract.add_argument("--source", action="append", required=True, type=Path, help="a source folder (repeatable)")
    extract.add_argument("--out", type=Path, default=LANDMARKS_DIR, help=f"cache folder (default {LANDMARKS_DIR})")
    extract.add_argument("--teacher-labels", action="append", type=Path, default=[],
                         help="take the teacher's hands from this distilled dataset (repeatable; `make distill`) "
                              "instead of running the teacher, and run FastHand on the images it labelled")
    extract.add_argument("--teacher-only", action="store_true",
                         help="with --teacher-labels: do not run FastHand (its hands stay missing)")
    add_extraction_options(extract)
    clips = commands.add_parser("clips", help="cache both pipelines' tracked hands on every frame of some videos")
    clips.add_argument("--clip", action="append", required=True, type=Path, help="a video file (repeatable)")
    clips.add_argument("--out", type=Path, default=CLIPS_DIR, help=f"cache folder (default {CLIPS_DIR})")
    add_extraction_options(clips)
    for name, text in (("train", "train the sets' classifiers on their training splits"),
                       ("evaluate", "accuracy and confusion PNGs on the held-out splits"),
                       ("flicker", "label changes per second on the cached clips, per hysteresis length")):
        parser = commands.add_parser(name, help=text)
        parser.add_argument("sets", nargs="+", choices=GESTURE_SETS, help="gesture sets")
        if name == "train":
            parser.add_argument("--out", type=Path, default=GESTURE_MODELS_DIR,
                                help="folder for the <set>.npz model files (default: the runtime's)")
            parser.add_argument("--epochs", type=int,
                                help="passes over the data (default: the set's, train.py SET_SETTINGS)")
            parser.add_argument("--seed", type=int, default=TrainSettings.seed, help="random seed")
        else:
            parser.add_argument("--models", type=Path, default=GESTURE_MODELS_DIR,
                                help="folder with the <set>.npz model files (default: the runtime's)")
            parser.add_argument("--out", type=Path, default=Path("out/gestures"), help="report folder")
        if name == "flicker":
            parser.add_argument("--clips", type=Path, default=CLIPS_DIR, help=f"tracked clips (default {CLIPS_DIR})")
            parser.add_argument("--holds", type=hold_list, default=HOLDS, help="hysteresis lengths (frames)")
        else:
            parser.add_argument("--cache", type=Path, default=LANDMARKS_DIR, help=f"landmarks (default {LANDMARKS_DIR})")
            parser.add_argument("--validation", action="store_true",
                                help="train on / report the validation part of the training split, not the "
                                     "held-out test split (for choosing settings)")


def run_extract(args: argparse.Namespace) -> int:
    extractor = fasthand = None
    stills = distilled_stills(args.teacher_labels) if args.teacher_labels else {}
    for folder in args.source:
        if cache_path(args.out, folder.name).is_file() and not args.overwrite:
            print(f"{folder.name}: cached already (--overwrite extracts again)")
            continue
        if args.teacher_labels:
            cache = teacher_from_labels(stills, folder.name, args.teacher_labels)
            if not args.teacher_only:
                fasthand = fasthand or fasthand_pipeline(args.exports)
                cache = add_fasthand(cache, folder, fasthand)
        else:
            extractor = extractor or LandmarkExtractor(args.exports, args.peer_models)
            cache = extract_source(folder, extractor)
        print(f"{folder.name}: {len(cache)} images -> {save_cache(cache, args.out)}")
    return 0


def run_clips(args: argparse.Namespace) -> int:
    pipelines = {}
    for clip in args.clip:
        for name in CLIP_PIPELINES:
            if tracks_path(args.out, clip.stem, name).is_file() and not args.overwrite:
                continue
            folder = args.exports if name == "fasthand" else args.peer_models
            pipeline = pipelines.setdefault(name, make_pipeline(name, folder, max_hands=2))
            tracks = track_clip(clip, pipeline, name)
            print(f"{clip.name} {name}: {len(tracks.frame)} hands in {tracks.frames} frames -> "
                  f"{save_tracks(tracks, args.out)}")
    return 0


def run_train(args: argparse.Namespace) -> int:
    for gesture_set in args.sets:
        settings = replace(set_settings(gesture_set), seed=args.seed)
        settings = replace(settings, epochs=args.epochs) if args.epochs else settings
        model = train_gestures(build_examples(gesture_set, args.cache, args.validation), settings)
        print(f"{gesture_set}: {model.training['train_hands']} training hands -> "
              f"{model.save(gesture_model_path(gesture_set, args.out))}")
    return 0


def run_evaluate(args: argparse.Namespace) -> int:
    reports = {}
    for gesture_set in args.sets:
        model = GestureModel.load(gesture_model_path(gesture_set, args.models))
        reports[gesture_set] = evaluate_model(model, build_examples(gesture_set, args.cache, args.validation))
        for pipeline, entry in reports[gesture_set].items():
            png = write_confusion_png(entry, model.classes, args.out / f"{gesture_set}-{pipeline}.png",
                                      f"{gesture_set}, held out, {pipeline} landmarks")
            print(f"{gesture_set} {pipeline}: accuracy {entry['accuracy']:.3f} on {entry['hands']} hands "
                  f"(found in {entry['found']} labelled images, {entry['groups']} groups) -> {png}")
    _write_json(reports, args.out / "accuracy.json")
    return 0


def run_flicker(args: argparse.Namespace) -> int:
    clips = load_all_tracks(args.clips)
    table = {}
    for gesture_set in args.sets:
        model = GestureModel.load(gesture_model_path(gesture_set, args.models))
        table[gesture_set] = flicker_table(model, clips, args.holds)
        for pipeline, entry in table[gesture_set].items():
            rates = ", ".join(f"N={hold}: {rate:.2f}" for hold, rate in entry["hold_frames"].items())
            print(f"{gesture_set} {pipeline} ({entry['clips']} clips, {entry['seconds']} s of hands): "
                  f"label changes per second {rates}")
    _write_json(table, args.out / "flicker.json")
    return 0


def _write_json(record: dict, path: Path) -> None:
    write_json(path, record, str(path), indent=1)
    print(f"report: {path}")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m training.gestures", description=__doc__.split("\n\n")[0])
    add_commands(parser.add_subparsers(dest="command", required=True))
    return parser


RUNNERS = {"extract": run_extract, "clips": run_clips, "train": run_train, "evaluate": run_evaluate,
           "flicker": run_flicker}


@run_cli
def main(argv: list[str] | None = None) -> int:
    """Parse arguments and run one subcommand (errors become exit codes: runtime.errors.run_cli)."""
    args = build_parser().parse_args(argv)
    return RUNNERS[args.command](args)
