"""``python -m training.hand_heads``: train the presence and back-of-the-hand heads of a
landmark network on its frozen trunk, and write a landmarks weights file that has them.

    python -m training.hand_heads --weights models/weights/landmarks-X.pt --out runs/heads/landmarks.pt \\
        --data labels:data/distilled/train --data backgrounds:../shared/data/backgrounds:train \\
        --val-data labels:data/distilled/val --val-data backgrounds:../shared/data/backgrounds:val \\
        --report-data labels:data/distilled/test --report-data backgrounds:../shared/data/backgrounds:test

Crops (training/hand_heads/crops.py) of the --data samples train the heads; the epoch and
the presence threshold are chosen on the --val-data crops; --report-data crops are only
measured. With --exports DIR (the detector and these landmarks exported: `python -m export
--out DIR --landmarks-weights WEIGHTS --detector-weights DETECTOR`) every set also gets the
crops of that detector's detections as the pipeline frames them, labelled by whether the
pipeline would report a labelled hand (training/hand_heads/pipeline_crops.py), and the epoch
is chosen by the presence AUC on those. The trunk and heatmap head are copied unchanged, so
the landmarks are exactly those of --weights. The written file keeps the input's history
(meta "stages" gains this stage) and its operating point, with tracking_confidence
replaced by the presence threshold of highest Youden's J on the validation crops
(``python -m training.calibrate`` refines it on the whole pipeline). A JSON report and a PNG of the validation curves and presence
distributions go next to --out.
Exit codes: 0 done, 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path

from runtime.errors import InputError, interruptible_imports, run_cli

with interruptible_imports(__name__):
    import torch

    from models.checkpoint import CheckpointError, load_weights, save_weights
    from models.landmark_net import LandmarkNet
    from runtime.output_paths import check_outputs, check_writable
    from training.calibrate import youden_threshold
    from training.evaluation.data import open_data
    from runtime.pipeline import HandPipeline
    from training.hand_heads.fit import code_datasets, figures, probabilities, train_heads
    from training.hand_heads.pipeline_crops import TRUNK_TOLERANCE, open_pipeline, trunk_difference
    from training.loops.tasks import to_input
    from training.plots import plot_hand_heads


@dataclass
class HeadsConfig:
    """Settings of one heads stage (see the module docstring and --help)."""

    weights: Path
    out: Path
    data: list[str]
    val_data: list[str]
    report_data: list[str] = field(default_factory=list)
    epochs: int = 40
    lr: float = 1e-3
    batch_size: int = 256
    per_background: int = 2
    limit: int = 0
    seed: int = 0
    threads: int = 1
    camera_effects: float = 0.0
    exports: Path | None = None


def with_hand_heads(weights: Path) -> tuple[LandmarkNet, dict]:
    """The landmark network of weights with freshly initialised hand heads, and its meta;
    InputError when the file is not landmark weights."""
    try:
        trained, meta = load_weights(weights, expected_kind="landmarks")
    except CheckpointError as err:
        raise InputError(f"--weights: {err}") from None
    arch = {key: value for key, value in trained.arch.items() if key not in ("hand_heads", "side_output")}
    network = LandmarkNet(**arch, hand_heads=True, side_output="back")
    trunk = {key: value for key, value in trained.state_dict().items() if not key.startswith("hand_heads.")}
    missing, unexpected = network.load_state_dict(trunk, strict=False)
    if unexpected or any(not key.startswith("hand_heads.") for key in missing):
        raise InputError(f"--weights {weights}: its weights do not fit the landmark network")
    return network.float(), meta


def detections_pipeline(exports: Path, network: LandmarkNet, threads: int) -> HandPipeline:
    """The pipeline of --exports whose detections give crops; InputError when its landmarks
    file is not network's trunk (the crops would be framed by other landmarks)."""
    pipeline = open_pipeline(exports, threads)

    @torch.no_grad()
    def heatmaps_of(crop):
        network.eval()
        return network(to_input(torch.from_numpy(crop[None]), torch.device("cpu"), channels_last=False))[0].numpy()

    difference = trunk_difference(pipeline, heatmaps_of)
    if not difference <= TRUNK_TOLERANCE:
        raise InputError(f"--exports {exports}: its landmarks file is not the trunk of --weights (heatmaps "
                         f"differ by {difference:.3g}); export these weights: python -m export --out {exports} "
                         "--landmarks-weights WEIGHTS --detector-weights DETECTOR")
    return pipeline


def run(config: HeadsConfig, command: str) -> dict:
    """Train, choose, measure and write (module docstring); returns the report."""
    torch.set_num_threads(config.threads)
    torch.manual_seed(config.seed)
    network, meta = with_hand_heads(config.weights)
    pipeline = detections_pipeline(config.exports, network, config.threads) if config.exports else None
    sets = {"train": config.data, "val": config.val_data, "report": config.report_data}
    coded = {}
    for name, specs in sets.items():
        if specs:
            coded[name] = code_datasets(network, open_data(specs, config.limit), config.seed + len(coded),
                                        config.per_background, mirror_share=0.5 if name == "train" else 0.0,
                                        desc=f"{name} crops", camera=config.camera_effects if name == "train" else 0.0,
                                        pipeline=pipeline)
    best, history = train_heads(network.hand_heads, coded["train"], coded["val"], config.epochs, config.lr,
                                config.batch_size, config.seed)
    presence, _ = probabilities(network.hand_heads, coded["val"])
    hands = coded["val"].presence.numpy() == 1
    threshold = youden_threshold(presence[hands], presence[~hands])
    report = {"weights": str(config.weights), "out": str(config.out), "config": json.loads(json.dumps(asdict(config), default=str)),
              "train": coded["train"].counts(), "val": best, "presence_threshold": threshold,
              "report": figures(network.hand_heads, coded["report"]) if "report" in coded else None,
              "history": history}
    stage = (f"{command}  # heads on a frozen trunk, {best['epoch']} epochs, val presence AUC "
             f"{best['presence_auc']:.4f}, handedness agreement {best['handedness_agreement']:.4f}")
    operating = dict(meta.get("operating_point") or {}, tracking_confidence=threshold["threshold"])
    written = dict(meta, stages=list(meta.get("stages", [])) + [stage], operating_point=operating,
                   hand_heads={key: report[key] for key in ("train", "val", "presence_threshold", "report")})
    save_weights(config.out, network, "landmarks", written)
    folder = config.out.parent
    (folder / f"{config.out.stem}-heads.json").write_text(json.dumps(report, indent=2, default=str) + "\n")
    plot_hand_heads(history, presence[hands], presence[~hands], folder / f"{config.out.stem}-heads.png")
    return report


def build_parser() -> argparse.ArgumentParser:
    defaults = HeadsConfig(Path(), Path(), [], [])
    parser = argparse.ArgumentParser(prog="python -m training.hand_heads", description=__doc__.splitlines()[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--weights", type=Path, required=True, help="landmarks weights whose trunk is used")
    parser.add_argument("--out", type=Path, required=True, help="the landmarks weights file to write")
    parser.add_argument("--data", action="append", required=True, help="training dataset spec (repeatable)")
    parser.add_argument("--val-data", action="append", required=True,
                        help="dataset spec that chooses the epoch and the presence threshold (repeatable)")
    parser.add_argument("--report-data", action="append", default=[], help="dataset spec only measured (repeatable)")
    parser.add_argument("--epochs", type=int, default=defaults.epochs, help="passes over the training crops")
    parser.add_argument("--lr", type=float, default=defaults.lr, help="Adam learning rate")
    parser.add_argument("--batch-size", type=int, default=defaults.batch_size, help="crops per step")
    parser.add_argument("--per-background", type=int, default=defaults.per_background,
                        help="windows cut from each hand-free photo")
    parser.add_argument("--limit", type=int, default=defaults.limit, help="samples per dataset at most (0: all)")
    parser.add_argument("--seed", type=int, default=defaults.seed, help="seed of crops, mirroring and training")
    parser.add_argument("--threads", type=int, default=defaults.threads, help="torch threads")
    parser.add_argument("--camera-effects", type=float, default=defaults.camera_effects, metavar="P",
                        help="share of the training crops given camera effects (motion blur, defocus, low "
                             "light, noise, JPEG), hands and no-hand crops alike")
    parser.add_argument("--exports", type=Path, default=None, metavar="DIR",
                        help="export folder of a detector and these landmarks: add the crops of its detections, "
                             "as the pipeline frames them, to every set")
    return parser


@run_cli
def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    args = build_parser().parse_args(argv)
    if args.epochs < 1 or args.batch_size < 1 or not args.lr > 0 or args.per_background < 0 or args.limit < 0:
        raise InputError("--epochs and --batch-size must be >= 1, --lr > 0, --per-background and --limit >= 0")
    if not 0.0 <= args.camera_effects <= 1.0:
        raise InputError(f"--camera-effects is a share of the crops in [0, 1], got {args.camera_effects}")
    config = HeadsConfig(**vars(args))
    check_outputs({"--weights": config.weights}, {"--out": config.out})
    check_writable("--out", config.out)
    report = run(config, "python -m training.hand_heads " + " ".join(argv))
    val, rep = report["val"], report["report"]
    print(f"val: presence AUC {val['presence_auc']:.4f}, handedness agreement {val['handedness_agreement']:.4f} "
          f"(epoch {val['epoch']}); presence threshold {report['presence_threshold']['threshold']:.3f}")
    if rep:
        print(f"report: presence AUC {rep['presence_auc']:.4f}, handedness agreement {rep['handedness_agreement']:.4f}")
    print(f"wrote {config.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
