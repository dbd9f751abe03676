"""Frame sources: image, video, folder, demo, and clear errors for bad ones."""

import cv2
import numpy as np
import pytest

from runtime.errors import SourceError
from runtime.sources import CameraSource, DemoSource, FolderSource, ImageSource, VideoSource, open_source, read_frames


def write_video(path, frames=6, size=(96, 64)):
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 10, size)
    for i in range(frames):
        frame = np.full((size[1], size[0], 3), 20 * i, np.uint8)
        writer.write(frame)
    writer.release()
    return path


def test_image_and_folder(tmp_path):
    for i in range(3):
        cv2.imwrite(str(tmp_path / f"img_{i}.png"), np.full((20, 30, 3), i * 50, np.uint8))
    (tmp_path / "notes.txt").write_text("not an image")
    image = open_source(str(tmp_path / "img_1.png"))
    assert isinstance(image, ImageSource)
    frames = list(image)
    assert len(frames) == 1 and frames[0].shape == (20, 30, 3) and frames[0][0, 0, 0] == 50
    folder = open_source(str(tmp_path))
    assert isinstance(folder, FolderSource)
    assert [int(f[0, 0, 0]) for f in folder] == [0, 50, 100]


def test_video(tmp_path):
    source = open_source(str(write_video(tmp_path / "clip.mp4")))
    assert isinstance(source, VideoSource) and source.fps == pytest.approx(10, abs=0.5)
    with source:
        frames = list(source)
    assert len(frames) == 6 and frames[0].shape == (64, 96, 3) and frames[0].dtype == np.uint8


def test_read_frames_stops_at_the_cap_and_gives_the_frame_rate(tmp_path):
    clip = write_video(tmp_path / "clip.mp4")
    frames, fps = read_frames(str(clip), 4)
    assert len(frames) == 4 and fps == pytest.approx(10, abs=0.5)
    assert len(read_frames(str(clip))[0]) == 6


def test_grayscale_png_comes_out_bgr(tmp_path):
    cv2.imwrite(str(tmp_path / "gray.png"), np.full((10, 12), 77, np.uint8))
    (frame,) = list(open_source(str(tmp_path / "gray.png")))
    assert frame.shape == (10, 12, 3)


@pytest.mark.parametrize("name, content, fragment", [
    ("broken.jpg", b"\xff\xd8\xff\xe0 truncated jpeg", "cannot decode"),
    ("empty.png", b"", "cannot decode"),
    ("broken.mp4", b"\x00\x00\x00\x18ftypmp42 not really a video" * 4, "cannot read a frame"),
    ("notes.txt", b"hello, this is text", "not a video or an image"),
])
def test_bad_files_are_named(tmp_path, name, content, fragment):
    (tmp_path / name).write_bytes(content)
    with pytest.raises(SourceError, match=fragment):
        open_source(str(tmp_path / name))


def test_missing_path_empty_folder_and_closed_camera(tmp_path):
    with pytest.raises(SourceError, match="no such file"):
        open_source(str(tmp_path / "nothing.mp4"))
    (tmp_path / "empty").mkdir()
    with pytest.raises(SourceError, match="folder has no images"):
        open_source(str(tmp_path / "empty"))
    with pytest.raises(SourceError, match="camera 97 did not open"):
        CameraSource(97)


def test_demo_source_yields_bgr_frames_with_labels():
    demo = DemoSource(num_frames=3)
    frames = list(demo)
    assert len(frames) == 3 and all(f.shape == (480, 640, 3) and f.dtype == np.uint8 for f in frames)
    samples = list(demo.samples())
    assert np.array_equal(samples[0].image, frames[0])
    assert all(len(s.hands) == 1 and s.hands[0].keypoints.shape == (21, 2) for s in samples)
    x1, y1, x2, y2 = samples[0].hands[0].box
    assert 0 <= x1 < x2 <= 640 and 0 <= y1 < y2 <= 480


def test_demo_source_plays_the_clip_again_past_its_end():
    demo = DemoSource()
    length = len(demo.labels)
    frames = list(DemoSource(length + 2))
    assert len(frames) == length + 2
    assert np.array_equal(frames[length], frames[0]) and np.array_equal(frames[length + 1], frames[1])


def test_demo_source_without_its_clip_says_how_to_get_it(tmp_path):
    with pytest.raises(SourceError, match="demo clip is missing.*make demo-clip"):
        DemoSource(3, folder=tmp_path)


def test_demo_source_with_corrupt_labels_says_how_to_remake_them(tmp_path):
    write_video(tmp_path / "demo.mp4")
    (tmp_path / "labels.npz").write_bytes(b"PK\x03\x04 not a zip")
    with pytest.raises(SourceError, match="demo labels cannot be read.*make demo-clip"):
        DemoSource(3, folder=tmp_path)


def test_a_folder_skips_an_undecodable_image_and_names_each_frame(tmp_path, caplog):
    import logging

    for name in ("a.png", "c.png"):
        cv2.imwrite(str(tmp_path / name), np.full((20, 30, 3), 100, np.uint8))
    (tmp_path / "b.jpg").write_bytes(b"\xff\xd8\xff\xe0 truncated jpeg")
    source = FolderSource(tmp_path)
    names = []
    with caplog.at_level(logging.WARNING, logger="fasthand"):
        for frame in source:
            names.append(source.frame_name)
    assert names == ["a.png", "c.png"] and source.skipped == ["b.jpg"]
    assert "b.jpg" in caplog.text and "cannot decode" in caplog.text
