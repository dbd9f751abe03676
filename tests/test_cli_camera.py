"""The camera CLI on an image, a video and the demo; bad input exits 2 with a message; Ctrl-C is clean."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from runtime import camera
from runtime.sources import FrameSource

REPO = Path(__file__).resolve().parent.parent


def cli(*args, cwd=REPO, timeout=120):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    return subprocess.run([sys.executable, "-m", "runtime.camera", *map(str, args)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout)


def video_frame_count(path) -> int:
    capture = cv2.VideoCapture(str(path))
    assert capture.isOpened(), f"{path} does not open"
    count = 0
    while capture.read()[0]:
        count += 1
    capture.release()
    return count


def json_lines(path) -> list[dict]:
    return [json.loads(line) for line in Path(path).read_text().splitlines()]


def write_video(path, frames=5, size=(160, 120)):
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 10, size)
    for i in range(frames):
        frame = np.zeros((size[1], size[0], 3), np.uint8)
        cv2.circle(frame, (40 + 10 * i, 60), 20, (0, 180, 255), -1)
        writer.write(frame)
    writer.release()
    return path


def test_image_source(exported_models, tmp_path, capsys):
    cv2.imwrite(str(tmp_path / "hand.jpg"), np.full((90, 120, 3), 128, np.uint8))
    code = camera.main(["--source", str(tmp_path / "hand.jpg"), "--exports", str(exported_models), "--headless",
                        "--output", str(tmp_path / "o.mp4"), "--json", str(tmp_path / "o.jsonl")])
    assert code == 0
    records = json_lines(tmp_path / "o.jsonl")
    assert len(records) == 1 and set(records[0]) == {"frame", "time_ms", "hands", "image"}
    assert records[0]["image"] == "hand.jpg"
    assert video_frame_count(tmp_path / "o.mp4") == 1
    assert "provider: cpu" in capsys.readouterr().err


def test_video_source_with_max_frames(exported_models, tmp_path):
    clip = write_video(tmp_path / "clip.mp4", frames=6)
    code = camera.main(["--source", str(clip), "--exports", str(exported_models), "--headless", "--max-frames", "4",
                        "--max-hands", "1", "--detection-threshold", "0", "--output", str(tmp_path / "o.avi"),
                        "--json", str(tmp_path / "o.jsonl")])
    assert code == 0
    records = json_lines(tmp_path / "o.jsonl")
    assert [r["frame"] for r in records] == [0, 1, 2, 3]
    assert all(len(r["hands"]) == 1 and len(r["hands"][0]["landmarks"]) == 21 for r in records)
    assert video_frame_count(tmp_path / "o.avi") == 4


def test_demo_source_without_gui_writes_files(exported_models, tmp_path):
    result = cli("--source", "demo", "--exports", exported_models, "--max-frames", "3", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "no window" in result.stderr and "RANDOM" in result.stderr.upper()
    assert len(json_lines(tmp_path / "out" / "camera.jsonl")) == 3
    assert video_frame_count(tmp_path / "out" / "camera.mp4") == 3


@pytest.mark.parametrize("make_source, fragment", [
    (lambda d: d / "missing.mp4", "no such file"),
    (lambda d: (d / "notes.txt").write_text("text") and d / "notes.txt", "not a video or an image"),
    (lambda d: (d / "bad.png").write_bytes(b"\x89PNG broken") and d / "bad.png", "cannot decode"),
    (lambda d: (d / "empty").mkdir() or d / "empty", "folder has no images"),
])
def test_bad_sources_exit_2(exported_models, tmp_path, capsys, make_source, fragment):
    source = make_source(tmp_path)
    assert camera.main(["--source", str(source), "--exports", str(exported_models), "--headless"]) == 2
    assert fragment in capsys.readouterr().err


@pytest.mark.parametrize("device, message", [("-1", "is not a camera index: give 0 or more"),
                                             ("front", "'front' is not a camera index")])
def test_negative_or_non_numeric_device_is_refused_before_opencv(device, message):
    result = cli("--device", device, "--headless")              # -1 used to segfault inside OpenCV
    assert result.returncode == 2 and message in result.stderr and "Traceback" not in result.stderr


def test_camera_source_refuses_a_negative_index():
    from runtime.errors import SourceError
    from runtime.sources import CameraSource
    with pytest.raises(SourceError, match="not a camera"):
        CameraSource(-1)


def test_closed_camera_and_missing_models_exit_2_without_traceback(exported_models, tmp_path):
    result = cli("--device", "97", "--exports", exported_models, "--headless")
    assert result.returncode == 2 and "camera 97 did not open" in result.stderr
    result = cli("--source", "demo", "--exports", tmp_path / "nowhere", "--headless")
    assert result.returncode == 2 and "make export" in result.stderr
    assert "Traceback" not in result.stderr


@pytest.mark.parametrize("frame, fragment", [(np.zeros((0, 0, 3), np.uint8), "empty"),
                                             (np.zeros((8, 8, 2), np.uint8), "shape")])
def test_bad_frames_exit_2(exported_models, tmp_path, monkeypatch, capsys, frame, fragment):
    class BadSource(FrameSource):
        name, fps, sequential = "bad", 10.0, True

        def __iter__(self):
            yield np.zeros((8, 8, 3), np.uint8)
            yield frame

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            pass

    monkeypatch.setattr(camera, "open_source", lambda spec, demo_frames: BadSource())
    code = camera.main(["--source", "x", "--exports", str(exported_models), "--headless",
                        "--json", str(tmp_path / "o.jsonl")])
    assert code == 2 and fragment in capsys.readouterr().err
    assert len(json_lines(tmp_path / "o.jsonl")) == 1, "results before the bad frame are kept"


@pytest.mark.parametrize("stop_signal", [signal.SIGINT, signal.SIGTERM])
def test_sigint_leaves_readable_outputs(exported_models, tmp_path, stop_signal):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    out_video, out_json = tmp_path / "run.mp4", tmp_path / "run.jsonl"
    process = subprocess.Popen([sys.executable, "-m", "runtime.camera", "--source", "demo", "--exports",
                                str(exported_models), "--headless", "--max-frames", "100000",
                                "--output", str(out_video), "--json", str(out_json)],
                               cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and process.poll() is None:
            if out_json.exists() and len(out_json.read_text().splitlines()) >= 3:
                break
            time.sleep(0.1)
        assert process.poll() is None, process.communicate()[1]
        process.send_signal(stop_signal)
        _, stderr = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 128 + stop_signal, stderr
    assert "interrupted" in stderr and "Traceback" not in stderr
    records = json_lines(out_json)
    assert len(records) >= 3 and [r["frame"] for r in records] == list(range(len(records)))
    assert video_frame_count(out_video) == len(records)


def test_unwritable_outputs_exit_2(exported_models, tmp_path, capsys):
    cv2.imwrite(str(tmp_path / "f.png"), np.zeros((20, 20, 3), np.uint8))
    args = ["--source", str(tmp_path / "f.png"), "--exports", str(exported_models), "--headless"]
    assert camera.main(args + ["--output", str(tmp_path / "o.gif")]) == 2
    assert "unsupported video type" in capsys.readouterr().err
    (tmp_path / "file").write_text("x")
    assert camera.main(args + ["--json", str(tmp_path / "file" / "o.jsonl")]) == 2
    assert "is a file, not a folder" in capsys.readouterr().err
    assert camera.main(args + ["--output", str(tmp_path / "file" / "o.mp4")]) == 2
    assert "is a file, not a folder" in capsys.readouterr().err


@pytest.mark.skipif(camera.gui_available(), reason="this OpenCV can open windows")
def test_window_failure_turns_the_window_off(capsys):
    outputs = camera.Outputs(video=None, jsonl=None, show=True, banner=None)
    assert camera.show_frame(np.zeros((8, 8, 3), np.uint8), outputs) is False
    assert outputs.show is False and "going on without one" in capsys.readouterr().err


def test_folder_images_are_not_tracked_across(exported_models, tmp_path):
    frames = tmp_path / "frames"
    frames.mkdir()
    for i in range(3):
        cv2.imwrite(str(frames / f"{i}.png"), np.full((120, 160, 3), 90, np.uint8))
    (frames / "3.png").write_bytes(b"\x89PNG broken")
    code = camera.main(["--source", str(frames), "--exports", str(exported_models), "--headless",
                        "--detection-threshold", "0", "--max-hands", "1", "--json", str(tmp_path / "o.jsonl")])
    assert code == 0
    records = json_lines(tmp_path / "o.jsonl")
    assert len({r["hands"][0]["track_id"] for r in records}) == 3, "each photo of a folder starts without tracks"
    assert [r["image"] for r in records] == ["0.png", "1.png", "2.png"], "the broken 3.png is skipped"


def test_thresholds_default_to_the_model_files_and_can_be_given(exported_models, tmp_path, capsys):
    args = ["--source", "demo", "--exports", str(exported_models), "--headless", "--max-frames", "1",
            "--json", str(tmp_path / "o.jsonl")]
    assert camera.main(args) == 0
    assert "detection threshold 0.5, tracking confidence 0.38" in capsys.readouterr().err
    assert camera.main(args + ["--detection-threshold", "0.7", "--tracking-confidence", "0.2"]) == 0
    assert "detection threshold 0.7, tracking confidence 0.2" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        camera.main(args + ["--tracking-confidence", "1.5"])


class FailingCamera:
    """A cv2.VideoCapture stand-in that delivers `frames` frames, then nothing (an unplugged camera)."""

    def __init__(self, index, frames=4):
        self.left = frames

    def isOpened(self):
        return True

    def set(self, prop, value):
        return True

    def get(self, prop):
        return 30.0

    def read(self):
        self.left -= 1
        return (True, np.full((96, 128, 3), 70, np.uint8)) if self.left >= 0 else (False, None)

    def release(self):
        pass


def test_a_camera_lost_mid_stream_closes_the_outputs_and_exits_2(exported_models, tmp_path, capsys, monkeypatch):
    from runtime import sources

    class Cv2WithFailingCamera:
        """runtime.sources' view of OpenCV: the real module, but cameras are FailingCameras."""

        VideoCapture = FailingCamera

        def __getattr__(self, name):
            return getattr(cv2, name)

    monkeypatch.setattr(sources, "cv2", Cv2WithFailingCamera())
    out_json = tmp_path / "cam.jsonl"
    code = camera.main(["--device", "0", "--exports", str(exported_models), "--headless", "--json", str(out_json),
                        "--output", str(tmp_path / "cam.avi")])
    assert code == 2 and "stopped delivering frames" in capsys.readouterr().err
    assert len(json_lines(out_json)) == 4
    capture = cv2.VideoCapture(str(tmp_path / "cam.avi"))
    assert capture.isOpened() and capture.read()[0], "the video was closed properly"
