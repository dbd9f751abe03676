"""training.distill: confidence rules, media discovery, the dataset it writes, and (when
the peer models and shared data are present) a real teacher run."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from runtime.errors import InputError
from runtime.peer.model_sets import PEER_MODELS_DIR
from training.datasets import open_dataset
from training.distill import cli
from training.distill.confidence import (DRIFT, JITTER, LOW_PALM_SCORE, LOW_PRESENCE, NO_HAND, ONLY_CUT, OUTSIDE,
                                         TOO_SMALL, UNTRACKED, ConfidenceConfig, judge)
from training.media import IMAGE, VIDEO, find_media
from training.sample import inside_image
from training.distill.teacher import PeerTeacher, TeacherHand, hand_size, with_border

REPO = Path(__file__).resolve().parent.parent
SHARED_PHOTOS = REPO.parent / "shared" / "data" / "real_unlabelled" / "google-ai-edge__mediapipe-samples"
CONFIG = ConfidenceConfig()


def hand_at(x: float, y: float, size: float = 80.0, track_id: int = 1, **fields) -> TeacherHand:
    """A plausible hand: 21 points spread over a size x size square at (x, y)."""
    grid = np.stack(np.meshgrid(np.linspace(0, 1, 7), np.linspace(0, 1, 3)), axis=-1).reshape(21, 2)
    values = {"presence": 0.99, "palm_score": 0.9, "drift": 0.01, **fields}
    return TeacherHand((grid * size + [x, y]).astype(np.float32), track_id=track_id, **values)


def test_confident_still_hand_is_kept():
    assert judge([hand_at(10, 10)], 200, 200, CONFIG) is None
    assert hand_size(hand_at(10, 10).keypoints) == pytest.approx(80.0)


@pytest.mark.parametrize("hands, reason", [
    ([], NO_HAND),
    ([hand_at(10, 10, presence=0.5)], LOW_PRESENCE),
    ([hand_at(10, 10, palm_score=0.4)], LOW_PALM_SCORE),
    ([hand_at(10, 10, drift=0.2)], DRIFT),
    ([hand_at(10, 10, size=10)], TOO_SMALL),
    ([hand_at(150, 150)], OUTSIDE),
    ([hand_at(10, 10), hand_at(100, 100, presence=0.3)], LOW_PRESENCE),
])
def test_doubtful_images_are_rejected_with_their_reason(hands, reason):
    assert judge(hands, 200, 200, CONFIG) == reason


def test_cut_hands_are_kept_below_min_inside_but_only_beside_a_whole_hand():
    keep_cut = ConfidenceConfig(min_inside=0.0)
    cut = hand_at(150, 150)
    assert judge([cut], 200, 200, CONFIG) == OUTSIDE
    assert judge([cut], 200, 200, keep_cut) == ONLY_CUT
    assert judge([hand_at(10, 10), cut], 200, 200, keep_cut) is None
    assert judge([hand_at(10, 10), hand_at(150, 150, presence=0.5)], 200, 200, keep_cut) == LOW_PRESENCE


def test_video_frames_are_judged_against_their_neighbours():
    still = dict(palm_score=None, drift=None)
    before, now, after = hand_at(10, 10, **still), hand_at(14, 10, **still), hand_at(18, 10, **still)
    assert judge([now], 200, 200, CONFIG, ([before], [after])) is None
    jumped = hand_at(40, 10, **still)
    assert judge([jumped], 200, 200, CONFIG, ([before], [after])) == JITTER
    assert judge([now], 200, 200, CONFIG, ([], [after])) == UNTRACKED
    other_track = hand_at(10, 10, track_id=2, **still)
    assert judge([now], 200, 200, CONFIG, ([other_track], [after])) == UNTRACKED


def test_inside_image_uses_pixel_edges():
    points = np.array([[-0.5, 0.0], [-0.6, 0.0], [99.5, 49.5], [99.6, 10.0]])
    assert inside_image(points, 100, 50).tolist() == [True, False, True, False]


def write_video(path: Path, frames: int, size=(160, 120)) -> None:
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 10, size)
    for i in range(frames):
        writer.write(np.full((size[1], size[0], 3), 40 + 5 * i, np.uint8))
    writer.release()


def make_media(root: Path) -> None:
    (root / "photos" / "sub").mkdir(parents=True)
    (root / "clips").mkdir()
    for i in range(4):
        cv2.imwrite(str(root / "photos" / "sub" / f"{i}.png"), np.full((120, 160, 3), (0, 30, 60, 230)[i], np.uint8))
    (root / "photos" / "broken.jpg").write_bytes(b"not a jpeg")
    (root / "photos" / "notes.txt").write_text("not media")
    write_video(root / "clips" / "wave.mp4", 25)


def test_find_media_groups_by_top_folder_and_limits(tmp_path):
    make_media(tmp_path)
    files = find_media(tmp_path)
    assert {(f.group, f.kind) for f in files} == {("photos", IMAGE), ("clips", VIDEO)}
    assert len(files) == 6 and all(f.name.startswith(tmp_path.name + "/") for f in files)
    limited = find_media(tmp_path, limit_per_group=2)
    assert sum(f.group == "photos" for f in limited) == 2
    with pytest.raises(InputError, match="does not exist"):
        find_media(tmp_path / "missing")
    with pytest.raises(InputError, match="neither an image"):
        find_media(tmp_path / "photos" / "notes.txt")
    (tmp_path / "empty").mkdir()
    with pytest.raises(InputError, match="no images or videos"):
        find_media(tmp_path / "empty")


class MovingHandTeacher(PeerTeacher):
    """A teacher whose labels are known: one hand, moving 2 px right per video frame and
    jumping on frame 20; on stills a hand at (20, 15) unless the image is black, which it
    only doubts (presence 0.5) at first sight of a still whose mean grey level is above 200."""

    name = "scripted"
    paths: dict = {}

    def __init__(self) -> None:
        """No model files: label_still is PeerTeacher's, on the scripted label_image."""

    def label_image(self, frame, border=0.0):
        if frame.max() == 0:
            return []
        return [hand_at(20, 15, presence=0.5 if border == 0 and frame.mean() > 200 else 0.99)]

    def track_video(self, frames):
        for i, frame in enumerate(frames):
            yield frame, [hand_at(10 + 2 * i + (40 if i == 20 else 0), 20, palm_score=None, drift=None)]


def test_distill_writes_a_dataset_the_loader_reads(tmp_path, monkeypatch):
    make_media(tmp_path / "media")
    monkeypatch.setattr(cli, "open_teacher", lambda *args: MovingHandTeacher())
    out = tmp_path / "distilled"
    argv = ["--source", str(tmp_path / "media"), "--out", str(out), "--frame-step", "5", "--max-side", "80"]
    assert cli.main(argv) == 0
    info = json.loads((out / "info.json").read_text())
    assert list(info["sources"]) == ["media"]
    limited = cli.main(["--source", str(tmp_path / "media" / "photos"), "--source", str(tmp_path / "media" / "clips"),
                        "--out", str(tmp_path / "by_source"), "--frame-step", "5"])
    assert limited == 0
    groups = json.loads((tmp_path / "by_source" / "info.json").read_text())["sources"]
    photos, clips = groups["photos"], groups["clips"]
    assert photos == {"seen": 4, "kept": 3, "hands": 3, "kept_from_second_look": 1, "rejected": {NO_HAND: 1}}
    # frames 5, 10, 15 and 20 are candidates; 20 jumps away from its neighbours
    assert clips["seen"] == 4 and clips["kept"] == 3 and clips["rejected"] == {JITTER: 1}
    assert len(info["unreadable"]) == 1 and "broken.jpg" in info["unreadable"][0]
    dataset = open_dataset(f"labels:{out}")
    assert len(dataset) == 6
    sample = next(dataset[i] for i in range(len(dataset)) if "#frame" not in dataset[i].source)
    assert sample.image.shape == (60, 80, 3)  # scaled from 160x120 to --max-side 80
    expected = (hand_at(20, 15).keypoints + 0.5) * 0.5 - 0.5
    np.testing.assert_allclose(sample.hands[0].keypoints, expected, atol=1e-3)
    assert sample.hands[0].visible.all() and sample.source.startswith("teacher:mediapipe:media/photos/")
    frame_sources = [dataset[i].source for i in range(len(dataset)) if "#frame" in dataset[i].source]
    assert [s.rsplit("#frame", 1)[1] for s in frame_sources] == ["5", "10", "15"]
    assert cli.main(argv) == 2  # an existing dataset is not overwritten silently
    assert cli.main(argv + ["--overwrite"]) == 0


def test_distill_reports_a_missing_source(tmp_path, capsys):
    assert cli.main(["--source", str(tmp_path / "nothing"), "--out", str(tmp_path / "out")]) == 2
    assert "does not exist" in capsys.readouterr().err


@pytest.mark.skipif(not (REPO / PEER_MODELS_DIR / "hand_landmark_full.onnx").is_file(),
                    reason="peer models not fetched (make peer-models)")
def test_missing_teacher_models_name_the_fetch_command(tmp_path, capsys):
    make_media(tmp_path / "media")
    argv = ["--source", str(tmp_path / "media"), "--out", str(tmp_path / "out"), "--peer-models", str(tmp_path)]
    assert cli.main(argv) == 2
    assert "tools.fetch_peer_models" in capsys.readouterr().err


@pytest.mark.skipif(not SHARED_PHOTOS.is_dir(), reason="needs ../shared/data")
def test_official_teacher_labels_real_photos_with_handedness(peer_dir, tmp_path):
    photos = sorted(SHARED_PHOTOS.glob("*.jpg"))
    (tmp_path / "photos").mkdir()
    for photo in photos:
        (tmp_path / "photos" / photo.name).write_bytes(photo.read_bytes())
    out = tmp_path / "out"
    argv = ["--source", str(tmp_path / "photos"), "--out", str(out), "--peer-models", str(peer_dir)]
    assert cli.main(argv) == 0
    dataset = open_dataset(f"labels:{out}")
    assert len(dataset) >= 1
    for i in range(len(dataset)):
        for hand in dataset[i].hands:
            width, height = hand.box[2] - hand.box[0], hand.box[3] - hand.box[1]
            assert hand.visible.sum() >= 17 and min(width, height) > 20
            assert hand.handedness in ("left", "right")


def test_second_look_replaces_an_unsure_first_look_only_when_it_is_better():
    teacher = MovingHandTeacher()
    bright, dark = np.full((100, 100, 3), 230, np.uint8), np.full((100, 100, 3), 90, np.uint8)
    sure = lambda hands: judge(hands, 100, 100, CONFIG) is None  # noqa: E731
    hands, second = teacher.label_still(bright, sure)
    assert second and hands[0].presence == 0.99
    hands, second = teacher.label_still(bright, sure, border=0.0)
    assert not second and hands[0].presence == 0.5
    hands, second = teacher.label_still(dark, sure)
    assert not second and hands[0].presence == 0.99
    worse = MovingHandTeacher()
    worse.label_image = lambda frame, border=0.0: [hand_at(20, 15, presence=0.5 if border == 0 else 0.3)]
    hands, second = worse.label_still(bright, sure)
    assert not second and hands[0].presence == 0.5


def test_border_is_black_and_a_share_of_the_longer_side():
    frame = np.full((40, 100, 3), 7, np.uint8)
    bordered, pixels = with_border(frame, 0.25)
    assert pixels == 25 and bordered.shape == (90, 150, 3)
    assert (bordered[25:65, 25:125] == 7).all() and bordered[:25].max() == 0 and bordered[:, :25].max() == 0
    assert with_border(frame, 0.0) == (frame, 0)


@pytest.mark.skipif(not SHARED_PHOTOS.is_dir(), reason="needs ../shared/data")
def test_official_teacher_inside_a_border_labels_the_stills_pixels(peer_dir):
    teacher = PeerTeacher(peer_dir)
    frame = cv2.imread(str(SHARED_PHOTOS / "gr_android_hand_thumb_up.jpg"))
    plain, bordered = teacher.label_image(frame), teacher.label_image(frame, 0.25)
    assert len(plain) == len(bordered) == 1
    moved = np.linalg.norm(plain[0].keypoints - bordered[0].keypoints, axis=1).mean()
    assert moved < 0.05 * hand_size(plain[0].keypoints)


def test_command_line_defaults_are_the_config_defaults():
    config = cli.parse_args(["--source", "clips", "--out", "data/mine"])
    assert config == cli.DistillConfig(sources=["clips"], out=Path("data/mine"))
    changed = cli.parse_args(["--source", "a", "--source", "b", "--out", "o", "--frame-step", "5",
                              "--max-side", "0", "--overwrite", "--max-drift", "0.2"])
    assert (changed.sources, changed.frame_step, changed.max_side, changed.overwrite) == (["a", "b"], 5, 0, True)
    assert changed.confidence.max_drift == 0.2
    assert cli.parse_args(["--source", "a", "--out", "o", "--retry-border", "0"]).retry_border == 0.0
