"""benchmarks/accuracy.py and benchmarks/stills.py: agreement, the unlabelled walker, the CLI
(the scoring of labelled stills is the library's: tests/test_evaluation.py)."""

import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from benchmarks import accuracy
from benchmarks.stills import plan_stills, read_stills
from tests.test_evaluation import found_hand, labelled_hand
from training.labels_json import write_labels
from training.media import evenly_spaced

REPO = Path(__file__).resolve().parent.parent
REAL_VAL = REPO.parent / "shared" / "data" / "real_val"


def test_agreement_takes_the_peer_as_reference():
    hand = labelled_hand()
    side = float(max(hand.box[2] - hand.box[0], hand.box[3] - hand.box[1]))
    peer = [found_hand(hand.keypoints, hand.box), found_hand(hand.keypoints + 300, hand.box + 300)]
    tally = accuracy.SourceTally(0.3)
    tally.add({"fasthand": [found_hand(hand.keypoints, hand.box)], "mediapipe": peer})
    tally.add({"fasthand": [], "mediapipe": peer})
    agreement = tally.report(["fasthand", "mediapipe"])["agreement"]
    assert agreement["stills_both_found"] == 1 and agreement["reference_hands"] == 2
    assert agreement["share_matched"] == 0.5 and agreement["pck@0.2_reference_box"] == 1.0
    shifted = accuracy.SourceTally(0.3)
    shifted.add({"fasthand": [found_hand(hand.keypoints + [0.25 * side, 0], hand.box)], "mediapipe": peer[:1]})
    assert shifted.agreement()["pck@0.2_reference_box"] == 0.0
    assert shifted.agreement()["mean_distance_px"] == pytest.approx(0.25 * side, rel=1e-5)
    tally.merge(shifted)
    report = tally.report(["fasthand", "mediapipe"])
    assert report["stills"] == 3 and report["fasthand"]["with_hand"] == 2 and report["mediapipe"]["with_hand"] == 3
    assert report["agreement"]["matched"] == 2 and report["agreement"]["pck@0.2_reference_box"] == 0.5


@pytest.fixture
def media_tree(tmp_path) -> Path:
    """Two sources (one with a sub-folder, an 11-frame video and a corrupt image), a top-level image, a text file."""
    root = tmp_path / "media"
    (root / "a" / "sub").mkdir(parents=True)
    (root / "b").mkdir()
    rng = np.random.default_rng(0)
    cv2.imwrite(str(root / "a" / "x.jpg"), rng.integers(0, 255, (48, 64, 3), dtype=np.uint8))
    cv2.imwrite(str(root / "a" / "sub" / "y.PNG"), rng.integers(0, 255, (48, 64, 3), dtype=np.uint8))
    cv2.imwrite(str(root / "z.bmp"), rng.integers(0, 255, (48, 64, 3), dtype=np.uint8))
    (root / "b" / "broken.jpg").write_bytes(b"not a jpeg at all")
    (root / "b" / "notes.txt").write_text("ignored")
    writer = cv2.VideoWriter(str(root / "b" / "clip.avi"), cv2.VideoWriter_fourcc(*"MJPG"), 10, (64, 48))
    for i in range(11):
        writer.write(np.full((48, 64, 3), 20 * i, np.uint8))
    writer.release()
    return root


def test_walker_finds_images_and_video_frames_and_skips_corrupt_files(media_tree):
    unreadable = []
    refs = plan_stills(media_tree, 4, 0, unreadable)
    stills = list(read_stills(refs, unreadable))
    names = {s.ref.name for s in stills}
    assert {s.ref.source for s in stills} == {"a", "b", media_tree.name}
    assert {str(media_tree / "a" / "x.jpg"), str(media_tree / "a" / "sub" / "y.PNG")} <= names
    frames = sorted(s.ref.frame for s in stills if s.ref.frame is not None)
    assert frames == [0, 4, 8] and len(stills) == 6
    brightness = [s.image.mean() for s in sorted(stills, key=lambda s: s.ref.frame or 0) if s.ref.frame is not None]
    assert brightness[0] < brightness[1] < brightness[2]  # the frames asked for, not the first three
    assert [u.path for u in unreadable] == [str(media_tree / "b" / "broken.jpg")]
    limited = plan_stills(media_tree, 1, 3, [])
    assert [r.frame for r in limited if r.source == "b"] == [None, 5, 10]  # of broken.jpg, frames 0..10
    assert evenly_spaced(list(range(10)), 4) == [0, 3, 6, 9] and evenly_spaced([1, 2], 5) == [1, 2]


@pytest.fixture
def labels_dir(tmp_path) -> Path:
    """Three synthetic 160x120 frames (six hands) in the labels.json layout."""
    from training.datasets.synthetic import SyntheticDataset
    from training.synth.synth_config import SynthConfig

    folder = tmp_path / "labelled"
    (folder / "images").mkdir(parents=True)
    dataset = SyntheticDataset("frames", 3, 11, SynthConfig(frame_size=(160, 120)))
    pairs = []
    for i in range(len(dataset)):
        sample = dataset[i]
        cv2.imwrite(str(folder / "images" / f"{i}.png"), sample.image)
        pairs.append((sample, f"images/{i}.png"))
    write_labels(folder, pairs, {"generator": "tests"})
    return folder


def labelled_hands(folder: Path) -> int:
    return sum(any(k[2] for k in h["keypoints"]) for r in json.loads((folder / "labels.json").read_text())
               for h in r["hands"])


def test_fasthand_on_labelled_data(exported_models, labels_dir, tmp_path, capsys):
    out = tmp_path / "r.json"
    code = accuracy.main(["--models", "fasthand", "--exports", str(exported_models), "--data",
                          f"labels:{labels_dir}", "--detection-threshold", "1.0", "--json", str(out)])
    assert code == 0
    entry = json.loads(out.read_text())["labelled"][f"labels:{labels_dir}"]
    hands = labelled_hands(labels_dir)
    assert entry["samples"] == 3 and entry["fasthand"]["headline"] == "pipeline" and hands > 0
    detected = entry["fasthand"]["pipeline"]  # a detector that accepts no score finds nothing
    assert detected["hands"] == hands and detected["recall"] == 0.0 and detected["pck@0.2_box"] == 0.0
    true_box = entry["fasthand"]["true_box"]
    assert true_box["hands"] == true_box["hands_found"] == hands and 0.0 <= true_box["pck@0.2_box"] <= 1.0
    assert true_box["epe_px_found_hands"] > 0
    assert "pipeline*" in capsys.readouterr().out


def test_fasthand_on_unlabelled_data_warns_of_corrupt_files(exported_models, media_tree, tmp_path):
    out = tmp_path / "r.json"
    done = subprocess.run([sys.executable, str(REPO / "benchmarks" / "accuracy.py"), "--models", "fasthand",
                           "--exports", str(exported_models), "--unlabelled", str(media_tree), "--video-step", "5",
                           "--json", str(out)], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "WARNING: 1 unreadable file(s)" in done.stderr and "broken.jpg" in done.stderr
    report = json.loads(out.read_text())["unlabelled"]
    assert report["all"]["stills"] == 6 and set(report["sources"]) == {"a", "b", media_tree.name}
    assert "agreement" not in report["all"] and 0.0 <= report["all"]["fasthand"]["share_with_hand"] <= 1.0


@pytest.mark.parametrize("args, message", [
    (["--models", "fasthand", "--data", "nosuchkind:1"], "--data nosuchkind:1"),
    (["--models", "fasthand"], "nothing to measure"),
    (["--models", "fasthand", "--data", "synth-frames:1", "--exports", "{empty}"], "make export"),
    (["--models", "mediapipe", "--data", "synth-frames:1", "--peer-models", "{empty}"], "make peer-models"),
    (["--models", "fasthand", "--unlabelled", "{empty}/nope"], "no such folder"),
    (["--models", "fasthand", "--data", "synth-frames:1", "--match-iou", "0"], "--match-iou"),
])
def test_bad_input_exits_2(args, message, tmp_path, capsys):
    args = [a.replace("{empty}", str(tmp_path)) for a in args]
    assert accuracy.main(args) == 2
    assert message in capsys.readouterr().err


def test_unknown_models_are_an_argument_error(capsys):
    with pytest.raises(SystemExit) as stop:
        accuracy.main(["--models", "fasthand,openpose", "--data", "synth-frames:1"])
    assert stop.value.code == 2 and "fasthand,openpose" in capsys.readouterr().err


def test_both_models_labelled_and_agreement(peer_dir, exported_models, labels_dir, tmp_path):
    out = tmp_path / "r.json"
    code = accuracy.main(["--exports", str(exported_models), "--peer-models", str(peer_dir), "--data",
                          f"labels:{labels_dir}", "--unlabelled", str(labels_dir), "--json", str(out)])
    assert code == 0
    report = json.loads(out.read_text())
    peer = report["labelled"][f"labels:{labels_dir}"]["mediapipe"]
    assert peer["headline"] == "palm_region" and report["models"]["mediapipe"]["label"] == accuracy.LABELS["mediapipe"]
    for name in ("palm_region", "tracked_region"):
        assert peer[name]["hands"] == labelled_hands(labels_dir)
    agreement = report["unlabelled"]["all"]["agreement"]
    assert agreement["reference"] == accuracy.LABELS["mediapipe"] and report["unlabelled"]["all"]["stills"] == 3


def test_peer_on_real_val(peer_dir, tmp_path):
    if not (REAL_VAL / "labels.json").is_file():
        pytest.skip(f"{REAL_VAL} not available")
    out = tmp_path / "r.json"
    assert accuracy.main(["--models", "mediapipe", "--peer-models", str(peer_dir), "--data", f"labels:{REAL_VAL}",
                          "--limit", "2", "--json", str(out)]) == 0
    peer = json.loads(out.read_text())["labelled"][f"labels:{REAL_VAL}"]["mediapipe"]
    for name in ("palm_region", "tracked_region"):
        assert peer[name]["hands"] == 2 and 0.0 <= peer[name]["pck@0.2_box"] <= 1.0
