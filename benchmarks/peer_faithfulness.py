"""How faithfully our peer backend reproduces the official MediaPipe Hands, frame by frame.

    benchmarks/peer_faithfulness.py --official-python /tmp/mp/bin/python [--model mediapipe] \\
        [--data ../shared/data/real_unlabelled] [--json out/faithfulness.json]
    benchmarks/peer_faithfulness.py --official-python /tmp/mp/bin/python --golden tests/fixtures/mediapipe_golden.json

The golden is ``mp.solutions.hands.Hands`` of ``mediapipe==0.10.14``, installed in a
throwaway environment outside the project (``python -m venv /tmp/mp &&
/tmp/mp/bin/pip install mediapipe==0.10.14``) and run there by
benchmarks/official_mediapipe.py. Without it (no --official-python and no
$FASTHAND_MEDIAPIPE_PYTHON, or one that cannot import mediapipe) the script says so and
exits 0: a skip, not a failure.

Frames: per source folder of --data, up to --stills evenly spaced images (static mode:
detection on every image) and the first --clip-frames frames of up to --clips videos, run
twice (tracking, and detection on every frame). Every frame is decoded once here, scaled
to at most --max-side and saved as PNG, and both pipelines read those same PNGs.

Per source and mode: frames, the share of frames on which both find the same hands (as
many hands, each official hand matched one to one by landmark-box IoU >= 0.5), the mean
landmark distance over matched hands in units of the official hand's box size (larger
side of its landmarks' box), its 95th percentile, and the share of matched hands whose
handedness agrees (the official label assumes a mirrored image; ours does not, so the
official label is swapped before comparing: docs/handedness.md). Targets: same hands on at
least 98% of frames, mean distance at most 0.01.

--golden OUT records the official results on a few rendered frames of the demo sequence
into a small JSON fixture for tests/test_peer_golden.py. Exit code 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make the repository's packages importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from runtime.errors import FastHandError, InputError, interruptible_imports, run_cli

with interruptible_imports(__name__):
    import cv2
    import numpy as np
    from tqdm import tqdm

    from runtime.pipeline_choice import make_pipeline
    from runtime.boxes import box_iou
    from runtime.json_report import write_json
    from runtime.peer.model_sets import PEER_MODELS_DIR
    from runtime.peer.pipeline import landmark_box
    from runtime.sources import VideoSource
    from training.distill.cli import scale_to
    from training.media import IMAGE, VIDEO, evenly_spaced, find_media
    from training.synth.sequence import render_sequence

RECORDER = Path(__file__).resolve().parent / "official_mediapipe.py"
OFFICIAL_ENV = "FASTHAND_MEDIAPIPE_PYTHON"
COMPLEXITY = {"mediapipe": 1, "mediapipe-lite": 0}
"""model_complexity of mp.solutions.hands.Hands that each official model set reproduces."""
SAME_HAND_IOU = 0.5
TARGET_SAME_HANDS, TARGET_DISTANCE = 0.98, 0.01
GOLDEN_FRAMES = (0, 60, 120)
"""Frames of the rendered demo sequence (GOLDEN_SEQUENCE) the golden fixture records."""
GOLDEN_SEQUENCE = {"num_frames": max(GOLDEN_FRAMES) + 1, "seed": 0, "size": (640, 480)}
"""render_sequence arguments of the golden frames: rendered pixels, not the shipped clip's compressed ones."""
SWAP = {"Left": "Right", "Right": "Left"}


@dataclass
class Sequence:
    """Frames that one fresh pipeline runs through in order: name, source, mode, PNG paths."""

    name: str
    source: str
    static: bool
    frames: list[str] = field(default_factory=list)

    @property
    def mode(self) -> str:
        return "detect-every-frame" if self.static else "tracking"


def official_python(given: str | None) -> tuple[str | None, str]:
    """(interpreter path, "") when the official package can be imported, else (None, why not)."""
    python = given or os.environ.get(OFFICIAL_ENV)
    if not python:
        return None, f"no official MediaPipe environment: pass --official-python or set ${OFFICIAL_ENV}"
    try:
        done = subprocess.run([python, "-c", "import mediapipe; print(mediapipe.__version__)"],
                              capture_output=True, text=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return None, f"{python} cannot run ({exc})"
    if done.returncode != 0:
        return None, f"{python} cannot import mediapipe (pip install mediapipe==0.10.14 there)"
    return python, ""


def save_png(frame: np.ndarray, folder: Path, max_side: int) -> str:
    """Scale a BGR frame to at most max_side, write it as the next PNG in folder; returns its path."""
    path = folder / f"{len(list(folder.iterdir())):06d}.png"
    if not cv2.imwrite(str(path), scale_to(frame, max_side)[0]):
        raise OSError(f"could not write {path}; is the disk full?")
    return str(path)


def plan_sequences(data: Path, work: Path, args: argparse.Namespace) -> list[Sequence]:
    """Decode the frames of every source folder under data into PNGs in work; returns the sequences."""
    sequences = []
    for source in sorted(p for p in data.iterdir() if p.is_dir()):
        try:
            media = find_media(source)
        except ValueError:
            continue
        folder = work / source.name
        folder.mkdir(parents=True, exist_ok=True)
        stills = evenly_spaced([m for m in media if m.kind == IMAGE], args.stills)
        if stills:
            paths = [save_png(frame, folder, args.max_side) for frame in
                     (cv2.imread(str(m.path), cv2.IMREAD_COLOR) for m in stills) if frame is not None]
            sequences.append(Sequence(f"{source.name}/stills", source.name, True, paths))
        for clip in [m for m in media if m.kind == VIDEO][:args.clips]:
            try:
                video = VideoSource(clip.path)
            except FastHandError:
                continue
            with video:
                paths = [save_png(frame, folder, args.max_side) for frame, _ in zip(video, range(args.clip_frames))]
            for static in (False, True):
                sequences.append(Sequence(f"{clip.name}", source.name, static, paths))
    return sequences


def run_official(python: str, sequences: list[Sequence], model: str, max_hands: int, work: Path) -> list[list]:
    """The official results of every sequence: per sequence, per frame, {"hands", "palms",
    "regions"} (benchmarks/official_mediapipe.py), each hand {"landmarks", "label", "score"}."""
    jobs = {"model_complexity": COMPLEXITY[model], "max_hands": max_hands,
            "sequences": [{"name": s.name, "static": s.static, "frames": s.frames} for s in sequences]}
    jobs_path, results_path = work / "jobs.json", work / "official.json"
    jobs_path.write_text(json.dumps(jobs))
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    done = subprocess.run([python, str(RECORDER), str(jobs_path), str(results_path)], capture_output=True,
                          text=True, env=env)
    if done.returncode != 0:
        raise FastHandError(f"the official MediaPipe run failed: {done.stderr.strip()[-600:]}")
    return [s["frames"] for s in json.loads(results_path.read_text())["sequences"]]


def run_ours(sequences: list[Sequence], model: str, models_dir: str, max_hands: int) -> list[list]:
    """Our peer's results in the official results' format (handedness as the official label would say)."""
    results = []
    for sequence in tqdm(sequences, desc="our peer", unit="sequence"):
        pipeline = make_pipeline(model, models_dir, max_hands=max_hands, tracking=not sequence.static)
        frames = []
        for path in sequence.frames:
            hands = pipeline.process(cv2.imread(path, cv2.IMREAD_COLOR)).hands
            frames.append([{"landmarks": h.landmarks[:, :2].tolist(), "label": SWAP[h.handedness.label],
                            "score": h.handedness.score} for h in hands])
        results.append(frames)
    return results


def match_frame(official: list[dict], ours: list[dict]) -> tuple[bool, list[tuple[float, bool]]]:
    """(same hands found, [(distance in official box sizes, handedness agrees)] per matched pair)."""
    pairs, used = [], set()
    for hand in official:
        reference = np.asarray(hand["landmarks"], dtype=np.float64)
        box = landmark_box(reference)
        candidates = [(box_iou(box, landmark_box(np.asarray(o["landmarks"])))[0, 0], k)
                      for k, o in enumerate(ours) if k not in used]
        iou, k = max(candidates, default=(0.0, -1))
        if iou < SAME_HAND_IOU:
            continue
        used.add(k)
        size = max(float(box[2] - box[0]), float(box[3] - box[1]), 1.0)
        distance = float(np.linalg.norm(np.asarray(ours[k]["landmarks"]) - reference, axis=1).mean()) / size
        pairs.append((distance, ours[k]["label"] == hand["label"]))
    return len(pairs) == len(official) == len(ours), pairs


def summarise(official_frames: list[list], our_frames: list[list]) -> dict:
    """Figures of a group of frames: frames, same_hands, mean/p95 distance, handedness agreement."""
    same, distances, agree = [], [], []
    for official, ours in zip(official_frames, our_frames):
        is_same, pairs = match_frame(official, ours)
        same.append(is_same)
        distances += [d for d, _ in pairs]
        agree += [a for _, a in pairs]
    return {"frames": len(same), "official_hands": sum(len(f) for f in official_frames),
            "our_hands": sum(len(f) for f in our_frames), "same_hands": float(np.mean(same)) if same else None,
            "mean_distance": float(np.mean(distances)) if distances else None,
            "p95_distance": float(np.percentile(distances, 95)) if distances else None,
            "handedness_agreement": float(np.mean(agree)) if agree else None}


def compare(sequences: list[Sequence], official: list[list], ours: list[list]) -> dict:
    """{"groups": {"source / mode": figures}, "all": {mode: figures}}."""
    grouped: dict[str, tuple[list, list]] = {}
    for sequence, a, b in zip(sequences, official, ours):
        for key in (f"{sequence.source} / {sequence.mode}", f"all / {sequence.mode}"):
            group = grouped.setdefault(key, ([], []))
            group[0].extend(frame["hands"] for frame in a)
            group[1].extend(b)
    return {key: summarise(*frames) for key, frames in sorted(grouped.items(), key=lambda kv: kv[0].startswith("all"))}


def _cell(value) -> str:
    return "-" if value is None else f"{value:.4f}" if isinstance(value, float) else str(value)


def table(figures: dict) -> str:
    """The comparison as a Markdown table."""
    lines = ["| source / mode | frames | hands official / ours | same hands | mean distance | p95 distance | "
             "handedness agrees |", "| --- | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for key, f in figures.items():
        lines.append(f"| {key} | {f['frames']} | {f['official_hands']} / {f['our_hands']} | {_cell(f['same_hands'])} | "
                     f"{_cell(f['mean_distance'])} | {_cell(f['p95_distance'])} | {_cell(f['handedness_agreement'])} |")
    return "\n".join(lines)


def golden_frames_of(indices) -> list[np.ndarray]:
    """The HxWx3 uint8 BGR frames at indices of the golden sequence (GOLDEN_SEQUENCE)."""
    wanted = set(indices)
    return [sample.image for k, sample in enumerate(render_sequence(**GOLDEN_SEQUENCE)) if k in wanted]


def record_golden(python: str, out: Path, model: str, work: Path) -> None:
    """Write the official results on GOLDEN_FRAMES of the golden sequence (static mode) to out."""
    folder = work / "golden"
    folder.mkdir()
    frames = golden_frames_of(GOLDEN_FRAMES)
    sequence = Sequence("demo", "demo", True, [save_png(frame, folder, 0) for frame in frames])
    results = run_official(python, [sequence], model, 2, work)[0]
    write_json(out, {"generator": "benchmarks/peer_faithfulness.py --golden", "mediapipe": "0.10.14",
                     "model_complexity": COMPLEXITY[model], "source": f"render_sequence({GOLDEN_SEQUENCE})",
                     "frames": [{"index": k, **found} for k, found in zip(GOLDEN_FRAMES, results)]},
               f"--golden {out}", indent=1)


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="benchmarks/peer_faithfulness.py", description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--official-python", default=None,
                        help=f"python of an environment with mediapipe==0.10.14 (default ${OFFICIAL_ENV})")
    parser.add_argument("--model", choices=tuple(COMPLEXITY), default="mediapipe", help="official model set")
    parser.add_argument("--peer-models", default=PEER_MODELS_DIR, help="folder with the peer's model files")
    parser.add_argument("--data", type=Path, default=Path("../shared/data/real_unlabelled"),
                        help="folder of source folders of images and videos")
    parser.add_argument("--stills", type=int, default=20, help="images per source, evenly spaced (default 20)")
    parser.add_argument("--clips", type=int, default=2, help="videos per source (default 2)")
    parser.add_argument("--clip-frames", type=int, default=60, help="first frames of each video (default 60)")
    parser.add_argument("--max-side", type=int, default=960, help="frames scaled to this longer side (default 960)")
    parser.add_argument("--max-hands", type=int, default=2, help="most hands per frame (default 2)")
    parser.add_argument("--golden", type=Path, default=None, metavar="OUT",
                        help="record the golden fixture of demo frames instead")
    parser.add_argument("--json", type=Path, default=None, help="also write the figures here")
    return parser.parse_args(argv)


@run_cli
def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    python, why = official_python(args.official_python)
    if python is None:
        print(f"skipped: {why}", file=sys.stderr)
        return 0
    with tempfile.TemporaryDirectory(prefix="faithfulness-") as scratch:
        work = Path(scratch)
        if args.golden is not None:
            record_golden(python, args.golden, args.model, work)
            print(f"wrote {args.golden}")
            return 0
        if not args.data.is_dir():
            raise InputError(f"--data {args.data}: no such folder")
        sequences = plan_sequences(args.data, work, args)
        official = run_official(python, sequences, args.model, args.max_hands, work)
        ours = run_ours(sequences, args.model, args.peer_models, args.max_hands)
    figures = compare(sequences, official, ours)
    print(table(figures))
    print(f"targets: same hands >= {TARGET_SAME_HANDS:.0%} of frames, mean distance <= {TARGET_DISTANCE} box sizes")
    if args.json:
        write_json(args.json, {"model": args.model, "figures": figures}, f"--json {args.json}", indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
