"""benchmarks/detector_scales.py: zoom windows, input sizes, the found counts, the CLI."""

import json

import cv2
import numpy as np
import pytest

from benchmarks import detector_scales as scales
from runtime.detector import Detection
from training.labels_json import write_labels
from training.sample import HandAnnotation, Sample


def test_zoom_window_is_centred_on_the_hand_and_kept_inside_the_frame():
    box = np.array([300.0, 220.0, 340.0, 260.0])
    assert scales.zoom_window(box, (640, 480), 1.0) == (0, 0, 640, 480)
    assert scales.zoom_window(box, (640, 480), 2.0) == (160, 120, 480, 360)
    corner = np.array([0.0, 0.0, 20.0, 20.0])
    assert scales.zoom_window(corner, (640, 480), 4.0) == (0, 0, 160, 120)
    assert scales.input_side(box, (160, 120, 480, 360), 256) == pytest.approx(40 * 256 / 320)


class WindowDetector:
    """Finds the hand at (300, 220)-(340, 260) of the full frame only in windows at most 320
    px wide (so: zoom >= 2), where it reports that box in window pixels."""

    score_threshold = 0.5

    def __init__(self):
        self.windows = []

    def detect(self, window):
        self.windows.append(window.shape)
        if window.shape[1] > 320:
            return [Detection(np.array([0, 0, 10, 10], np.float32), 0.9)]
        x0, y0 = 320 - window.shape[1] // 2, 240 - window.shape[0] // 2   # windows centred on the hand
        return [Detection(np.array([300 - x0, 220 - y0, 340 - x0, 260 - y0], np.float32), 0.9)]


def test_measure_counts_the_hand_as_found_where_the_detector_overlaps_it():
    frame = np.zeros((480, 640, 3), np.uint8)
    box = np.array([300.0, 220.0, 340.0, 260.0], np.float32)
    detector = WindowDetector()
    report = scales.measure_hands(detector, [(frame, box), (frame, box)], (1.0, 2.0, 4.0), 256, "test")
    assert report["hands"] == 2
    assert report["by_zoom"] == {"1": 0.0, "2": 1.0, "4": 1.0}
    assert detector.windows == [(480, 640, 3), (240, 320, 3), (120, 160, 3)] * 2
    # 40 px hand: 16 px of the input at zoom 1, 32 at zoom 2, 64 at zoom 4.
    assert report["by_size"]["0-24 px"] == {"windows": 2, "found": 0, "rate": 0.0}
    assert report["by_size"]["24-48 px"] == {"windows": 2, "found": 2, "rate": 1.0}
    assert report["by_size"]["48-96 px"] == {"windows": 2, "found": 2, "rate": 1.0}
    assert report["by_size"][">= 192 px"]["rate"] is None


@pytest.fixture
def labels_dir(tmp_path):
    folder = tmp_path / "labels"
    folder.mkdir()
    image = np.random.default_rng(0).integers(0, 255, (240, 320, 3), dtype=np.uint8)
    cv2.imwrite(str(folder / "a.png"), image)
    xs, ys = np.meshgrid(np.linspace(110, 150, 7), np.linspace(90, 130, 3))
    hand = HandAnnotation(np.stack([xs.ravel(), ys.ravel()], 1), np.ones(21, bool), [100, 80, 160, 140], "left")
    write_labels(folder, [(Sample(image, [hand]), "a.png")], {})
    return folder


def test_cli_writes_the_report_and_the_plot(exported_models, labels_dir, tmp_path, capsys):
    out, plot = tmp_path / "scales.json", tmp_path / "scales.png"
    code = scales.main(["--data", f"labels:{labels_dir}", "--exports", str(exported_models), "--zooms", "1,2",
                        "--threshold", "0.01", "--json", str(out), "--plot", str(plot)])
    assert code == 0
    report = json.loads(out.read_text())
    figures = report["sets"][f"labels:{labels_dir}"]
    assert report["threshold"] == pytest.approx(0.01) and figures["hands"] == 1
    assert set(figures["by_zoom"]) == {"1", "2"} and all(0.0 <= v <= 1.0 for v in figures["by_zoom"].values())
    assert sum(cell["windows"] for cell in figures["by_size"].values()) == 2
    assert plot.stat().st_size > 0
    assert "hands found, by zoom" in capsys.readouterr().out


@pytest.mark.parametrize("argv, message", [(["--zooms", "0.5,1"], "at least 1"), ([], "nothing to measure")])
def test_cli_refuses_bad_input(exported_models, labels_dir, argv, message, capsys):
    data = ["--data", f"labels:{labels_dir}"] if argv else []
    assert scales.main([*argv, *data, "--exports", str(exported_models)]) == 2
    assert message in capsys.readouterr().err


def test_cli_names_a_clip_it_cannot_read(exported_models, peer_dir, tmp_path, capsys):
    broken = tmp_path / "clip.mp4"
    broken.write_bytes(b"not a video")
    assert scales.main(["--clips", str(broken), "--exports", str(exported_models), "--peer-models", str(peer_dir)]) == 2
    assert "clip.mp4" in capsys.readouterr().err
