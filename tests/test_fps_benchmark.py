"""benchmarks/fps.py: per-stage statistics, modes, JSON report, and errors for unavailable providers."""

import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import onnxruntime as ort
import pytest

REPO = Path(__file__).resolve().parent.parent
STAGES = ("decode", "detector", "detector_model", "regions", "crop", "landmark_model", "postprocess",
          "runtime_overhead", "end_to_end")


def fps(*args, timeout=180):
    return subprocess.run([sys.executable, str(REPO / "benchmarks" / "fps.py"), *map(str, args)], cwd=REPO,
                          capture_output=True, text=True, timeout=timeout)


def check_report(report):
    assert report["provider"] == "cpu" and report["provider_requested"] == "cpu"
    for stage in STAGES:
        stats = report["stages_ms"][stage]
        assert stats["median"] <= stats["p90"] <= stats["p99"]
    assert report["fps"] > 0 and report["peak_rss_mb"] > 0
    assert report["runtime_peak_rss_mb"] <= report["peak_rss_mb"]


def test_demo_with_ground_truth_boxes(exported_models, tmp_path):
    result = fps("--exports", exported_models, "--frames", "6", "--warmup", "2", "--json", tmp_path / "r.json")
    assert result.returncode == 0, result.stderr
    report = json.loads((tmp_path / "r.json").read_text())
    check_report(report)
    assert report["mode"] == "boxes-from-labels" and "MODE: boxes-from-labels" in result.stdout
    assert report["hands_per_frame"] == 1.0 and report["landmark_model_fps"] > 0
    assert report["frame_size"] == [640, 480] and report["frames"] == 6
    assert "landmark model only" in result.stdout


def test_video_source_with_detector_boxes(exported_models, tmp_path):
    writer = cv2.VideoWriter(str(tmp_path / "clip.mp4"), cv2.VideoWriter_fourcc(*"mp4v"), 10, (128, 96))
    for i in range(4):
        writer.write(np.full((96, 128, 3), 40 * i, np.uint8))
    writer.release()
    result = fps("--exports", exported_models, "--source", tmp_path / "clip.mp4", "--frames", "8", "--warmup", "1",
                 "--json", tmp_path / "r.json")
    assert result.returncode == 0, result.stderr
    report = json.loads((tmp_path / "r.json").read_text())
    check_report(report)
    assert report["mode"] == "detector-boxes" and report["frames"] == 8 and report["distinct_frames"] == 3


@pytest.mark.skipif("CUDAExecutionProvider" in ort.get_available_providers(), reason="onnxruntime-gpu present")
def test_unavailable_provider_is_an_error(exported_models):
    result = fps("--exports", exported_models, "--provider", "tensorrt", "--frames", "2")
    assert result.returncode == 2 and "onnxruntime-gpu is not installed" in result.stderr
    assert "Traceback" not in result.stderr


def test_labels_need_the_demo_source(exported_models, tmp_path):
    cv2.imwrite(str(tmp_path / "f.png"), np.zeros((20, 20, 3), np.uint8))
    result = fps("--exports", exported_models, "--source", tmp_path / "f.png", "--boxes-from-labels", "--frames", "2")
    assert result.returncode == 2 and "needs the demo source" in result.stderr


def test_tracking_is_the_default_and_detect_every_frame_turns_it_off(exported_models, tmp_path):
    writer = cv2.VideoWriter(str(tmp_path / "clip.mp4"), cv2.VideoWriter_fourcc(*"mp4v"), 10, (128, 96))
    for i in range(3):
        writer.write(np.full((96, 128, 3), 50 * i, np.uint8))
    writer.release()
    for extra, mode, text in (((), "tracking", "tracking, detection interval 3"),
                              (("--detection-interval", "2"), "tracking", "tracking, detection interval 2"),
                              (("--no-tracking",), "detect-every-frame", "detect-every-frame")):
        result = fps("--exports", exported_models, "--source", tmp_path / "clip.mp4", "--frames", "3", "--warmup", "0",
                     "--json", tmp_path / "r.json", *extra)
        assert result.returncode == 0, result.stderr
        report = json.loads((tmp_path / "r.json").read_text())
        assert report["pipeline_mode"] == mode and f"model: FastHand ({text}, detection threshold 0.5, " in result.stdout
        assert report["thresholds"] == {"detection_threshold": 0.5, "tracking_confidence": 0.38,
                                        "follow_confidence": 0.38}


def test_cpu_clock_with_one_thread_and_resized_frames(exported_models, tmp_path):
    result = fps("--exports", exported_models, "--frames", "4", "--warmup", "1", "--threads", "1", "--clock", "cpu",
                 "--resize", "320x240", "--no-tracking", "--json", tmp_path / "r.json")
    assert result.returncode == 0, result.stderr
    report = json.loads((tmp_path / "r.json").read_text())
    check_report(report)
    assert report["clock"] == "cpu" and report["frame_size"] == [320, 240]
    assert report["engines"]["landmarks"]["threads"] == 1 and "stage (ms, cpu)" in result.stdout
    assert report["engines"]["landmarks"]["spinning"] is False and "threads 1, no spinning" in result.stdout
    assert report["hands_per_frame"] == 1.0
    assert report["stages_ms"]["landmark_model"]["median"] > 0


@pytest.mark.parametrize("argv, message", [(("--clock", "cpu"), "give --threads 1"),
                                           (("--int8", "--model", "mediapipe"), "needs --model fasthand"),
                                           (("--int8",), "python -m export --int8"),
                                           (("--resize", "640"), "is not WIDTHxHEIGHT"),
                                           (("--resize", "8x8"), "at least 16 pixels")])
def test_clock_and_resize_errors(exported_models, argv, message):
    result = fps("--exports", exported_models, "--frames", "2", *argv)
    assert result.returncode == 2 and message in result.stderr and "Traceback" not in result.stderr


def test_ctrl_c_reports_the_frames_timed_so_far(exported_models, tmp_path, monkeypatch, capsys):
    # In-process and clock-free: the real SIGINT is raised after the 1 warm-up frame and 5 timed
    # frames, so the test never waits on this machine's speed.
    import signal

    from benchmarks import fps as fps_module

    cv2.imwrite(str(tmp_path / "f.png"), np.full((96, 128, 3), 80, np.uint8))
    real_run_frame, calls = fps_module.run_frame, []

    def run_frame_then_ctrl_c(*args):
        calls.append(1)
        if len(calls) == 1 + 6:
            signal.raise_signal(signal.SIGINT)
        return real_run_frame(*args)

    monkeypatch.setattr(fps_module, "run_frame", run_frame_then_ctrl_c)
    # Ctrl-C must raise KeyboardInterrupt here even where the test runner was started in the
    # background (which makes it ignore SIGINT); a finite --frames fails rather than hangs.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        code = fps_module.main(["--exports", str(exported_models), "--source", str(tmp_path / "f.png"),
                                "--frames", "200", "--warmup", "1", "--json", str(tmp_path / "r.json")])
    finally:
        signal.signal(signal.SIGINT, previous)
    out, err = capsys.readouterr()
    assert code == 130 and "FPS" in out and "the figures are of the 5 frames timed before it" in err
    report = json.loads((tmp_path / "r.json").read_text())
    assert report["interrupted"] and report["frames"] == 5
