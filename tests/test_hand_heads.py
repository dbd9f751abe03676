"""Presence and back-of-the-hand heads (handedness heads in older files): the network, the
ONNX contract, the runtime, the training stage."""

import json
from dataclasses import replace

import cv2
import numpy as np
import onnx
import pytest
import torch

from models.checkpoint import load_weights, save_weights
from models.landmark_net import LandmarkNet, LandmarkOutputs
from training.hand_heads.crops import UNKNOWN, hand_crops, right_label
from training.negative_crops import slid_off
from training.hand_heads.fit import auc
from training.sample import HandAnnotation, Sample

TINY = dict(stem_channels=8, low_channels=8, middle_channels=[8, 8, 8], high_channels=[8, 16],
            decoder_channels=[8, 8, 8], repeats=1)


def test_heads_give_two_logits_and_leave_the_heatmaps_alone():
    torch.manual_seed(0)
    network = LandmarkNet(**TINY, hand_heads=True).eval()
    x = torch.randn(2, 3, 256, 256)
    heatmaps, logits = network.forward_all(x)
    assert heatmaps.shape == (2, 21, 64, 64) and logits.shape == (2, 2)
    assert torch.equal(network(x), heatmaps)
    assert network.arch["hand_heads"] is True and "hand_heads" not in LandmarkNet(**TINY).arch
    outputs = LandmarkOutputs(network)(x)
    assert LandmarkOutputs(network).output_names == ("heatmaps", "presence", "handedness")
    back = LandmarkNet(**TINY, hand_heads=True, side_output="back")
    assert LandmarkOutputs(back).output_names == ("heatmaps", "presence", "back") and back.arch["side_output"] == "back"
    with pytest.raises(ValueError, match="side_output"):
        LandmarkNet(**TINY, hand_heads=True, side_output="left")
    assert torch.allclose(outputs[1][:, 0], torch.sigmoid(logits[:, 0]))
    with pytest.raises(ValueError, match="no hand heads"):
        LandmarkNet(**TINY).forward_all(x)


@pytest.fixture(scope="module")
def heads_export(tmp_path_factory, exported_models):
    """A folder with the session's random detector and a landmarks file with back-of-the-hand heads."""
    from export.__main__ import main

    folder = tmp_path_factory.mktemp("heads")
    torch.manual_seed(1)
    weights = save_weights(folder / "landmarks.pt", LandmarkNet(hand_heads=True, side_output="back"), "landmarks",
                           {"steps": 1, "hand_heads": {"val": {"handedness_agreement": 0.95}}})
    assert main(["--out", str(folder), "--only", "landmarks", "--landmarks-weights", str(weights),
                 "--parity-count", "1"]) == 0
    (folder / "fasthand_detector.onnx").write_bytes((exported_models / "fasthand_detector.onnx").read_bytes())
    return folder


def test_the_file_has_the_two_outputs_described_and_the_runtime_reads_them(heads_export):
    from runtime.hand_side import right_from_back
    from runtime.pipeline import HandPipeline
    from runtime.results import Handedness

    proto = onnx.load(str(heads_export / "fasthand_landmarks.onnx"))
    assert [o.name for o in proto.graph.output] == ["heatmaps", "presence", "back"]
    layout = json.loads({p.key: p.value for p in proto.metadata_props}["output_layout"])
    assert {"heatmaps", "presence", "back"} <= set(layout) and "back of the hand" in layout["back"]
    pipeline = HandPipeline(heads_export, detection_threshold=0.0, tracking_confidence=0.0, max_hands=1)
    assert pipeline.landmark_session.info.hand_outputs
    frame = np.random.default_rng(0).integers(0, 255, (240, 320, 3), dtype=np.uint8)
    result = pipeline.process(frame)
    assert result.hands
    hand = result.hands[0]
    assert 0.0 <= hand.presence <= 1.0 and hand.handedness.label in ("Left", "Right")
    record = hand.to_json()
    assert record["presence"] == round(hand.presence, 4) and record["handedness"]["label"] == hand.handedness.label
    tensor, matrix = pipeline.estimator.preprocess(frame, hand.box)
    outputs = pipeline.estimator.infer(tensor)
    found = pipeline.decode(outputs, matrix)
    assert found.confidence == found.presence  # tracking follows presence, not the heatmap peaks
    assert outputs.right is None and 0.0 <= outputs.back <= 1.0
    assert found.handedness == Handedness.of_right_probability(right_from_back(found.landmarks, outputs.back))


def test_older_files_whose_heads_give_handedness_are_read_as_before(heads_export):
    from runtime.landmarks import LandmarkOutputs as Outputs
    from runtime.model_info import parse_model_info

    proto = onnx.load(str(heads_export / "fasthand_landmarks.onnx"), load_external_data=False)
    metadata = {p.key: p.value for p in proto.metadata_props}
    layout = json.loads(metadata["output_layout"])
    layout["handedness"] = layout.pop("back")
    older = parse_model_info(dict(metadata, output_layout=json.dumps(layout)), "x.onnx")
    assert older.side_output == "handedness" and older.hand_output_names == ("presence", "handedness")
    assert parse_model_info(metadata, "x.onnx").side_output == "back"
    points = np.zeros((21, 2))
    assert Outputs(np.zeros((21, 64, 64)), 0.9, right=0.7).right_probability(points) == 0.7
    assert Outputs(np.zeros((21, 64, 64)), 0.9).right_probability(points) is None


def test_handedness_is_reported_only_from_a_file_that_agreed_with_the_teacher(heads_export):
    from runtime.model_info import HANDEDNESS_MIN_AGREEMENT, parse_model_info

    proto = onnx.load(str(heads_export / "fasthand_landmarks.onnx"), load_external_data=False)
    metadata = {p.key: p.value for p in proto.metadata_props}
    assert float(metadata["handedness_agreement"]) == 0.95
    assert parse_model_info(metadata, "x.onnx").reports_handedness
    weak = dict(metadata, handedness_agreement=str(HANDEDNESS_MIN_AGREEMENT - 0.3))
    assert not parse_model_info(weak, "x.onnx").reports_handedness
    unsaid = {k: v for k, v in metadata.items() if k != "handedness_agreement"}
    assert not parse_model_info(unsaid, "x.onnx").reports_handedness


def test_the_frame_probe_reports_a_hand_filling_the_frame_where_the_detector_finds_none(heads_export):
    from runtime.pipeline import HandPipeline

    frame = np.random.default_rng(2).integers(0, 255, (200, 240, 3), dtype=np.uint8)
    settings = dict(detection_threshold=1.0, max_hands=2, tracking=False)
    probing = HandPipeline(heads_export, tracking_confidence=0.0, **settings)
    assert probing.probe_region(frame).tolist() == [0, 0, 240, 200]
    hands = probing.process(frame).hands
    assert len(hands) == 1 and hands[0].score == pytest.approx(hands[0].presence)
    track, found = probing.probe_pass(frame)
    assert found.presence == pytest.approx(hands[0].presence)  # the second pass, on the region the first framed
    assert np.allclose(hands[0].landmarks, found.landmarks, atol=1e-4)
    assert not HandPipeline(heads_export, tracking_confidence=0.0, frame_probe=False, **settings).process(frame).hands
    assert not HandPipeline(heads_export, tracking_confidence=1.0, **settings).process(frame).hands
    tracked = HandPipeline(heads_export, tracking_confidence=0.0, detection_threshold=1.0, max_hands=1)
    first, second = tracked.process(frame).hands, tracked.process(frame).hands
    assert len(first) == len(second) == 1 and second[0].track_id == first[0].track_id  # then followed


def test_the_probe_also_runs_where_every_detection_was_too_unsure_to_report(heads_export):
    from dataclasses import replace

    from runtime.pipeline import HandPipeline

    frame = np.random.default_rng(4).integers(0, 255, (200, 240, 3), dtype=np.uint8)
    for confidence, probes in ((1.0, 1), (0.0, 0)):
        pipeline = HandPipeline(heads_export, detection_threshold=0.0, tracking_confidence=confidence, tracking=False)
        calls = []
        probe = pipeline.probe_pass
        pipeline.probe_pass = lambda *args: calls.append(1) or probe(*args)
        assert pipeline.detector.detect(frame)
        hands = pipeline.process(frame).hands
        assert len(calls) == probes and bool(hands) == (confidence == 0.0)
    track, found = probe(frame)  # a probe hand where the unsure detection was: its box is not averaged with it
    box = pipeline.detector.detect(frame)[0].box.copy()
    pipeline.tracker.confidence = 1.0
    pipeline.probe_pass = lambda *args: (replace(track, region=box), found)
    pipeline.process(frame)
    assert [len(t.boxes) for t in pipeline.stabilizer.tracks] == [1]


def test_calibration_takes_the_detections_the_pipeline_takes_and_probes_every_frame(heads_export):
    from training import calibrate
    from training.evaluation.data import open_data
    from training.evaluation.detections import DETECTION_FLOOR
    from training.evaluation.model_files import ModelNames, open_models, resolve_models

    files = resolve_models(ModelNames(models=heads_export), scratch=heads_export)
    models = open_models(files, "cpu", DETECTION_FLOOR, calibrate.MAX_DETECTIONS)
    gathered = calibrate.gather(models, open_data(["synth-frames:3:0"], 0))
    assert any(len(found) > calibrate.MAX_HANDS for found in gathered.frames.detections)
    assert all(len(rows) <= calibrate.MAX_HANDS for rows in gathered.reported)  # the first two, repeats dropped
    assert len(gathered.probes) == len(gathered.reported) == 3


def test_on_video_a_run_of_frames_without_hands_is_probed_on_every_third(heads_export):
    from runtime.pipeline import HandPipeline

    frame = np.random.default_rng(3).integers(0, 255, (200, 240, 3), dtype=np.uint8)
    calls = []
    pipeline = HandPipeline(heads_export, detection_threshold=1.0, tracking_confidence=1.0, probe_interval=3)
    probe = pipeline.probe_pass
    pipeline.probe_pass = lambda *args: calls.append(pipeline.frame_index) or probe(*args)
    for _ in range(7):
        assert not pipeline.process(frame).hands
    assert calls == [0, 3, 6]
    pipeline.tracking, calls[:] = False, []
    for _ in range(3):
        pipeline.process(frame)
    assert calls == [7, 8, 9]
    with pytest.raises(ValueError, match="probe_interval"):
        HandPipeline(heads_export, probe_interval=0)


def test_files_without_heads_are_not_probed(exported_models):
    from runtime.pipeline import HandPipeline

    pipeline = HandPipeline(exported_models, detection_threshold=1.0, max_hands=1)
    frame = np.zeros((240, 320, 3), np.uint8)
    assert pipeline.probe_region(frame) is None and pipeline.probe_pass(frame) is None
    assert not pipeline.process(frame).hands


def test_files_without_heads_give_no_presence_or_handedness(exported_models):
    from runtime.pipeline import HandPipeline

    pipeline = HandPipeline(exported_models, detection_threshold=0.0, max_hands=1)
    assert not pipeline.landmark_session.info.hand_outputs
    result = pipeline.process(np.zeros((240, 320, 3), np.uint8))
    for hand in result.hands:
        assert hand.presence is None and hand.handedness is None
        assert "presence" not in hand.to_json() and "handedness" not in hand.to_json()


def test_mirroring_swaps_the_side_and_unknown_stays_unknown():
    assert right_label("right", False) == 1 and right_label("right", True) == 0
    assert right_label("left", True) == 1 and right_label("unknown", True) == UNKNOWN


def hand_at(x, y, side=60.0, handedness="right"):
    points = np.random.default_rng(0).uniform([x, y], [x + side, y + side], (21, 2))
    return HandAnnotation(points, np.ones(21, bool), np.array([x, y, x + side, y + side]), handedness)


def test_crops_are_one_positive_and_one_slid_off_negative_per_hand():
    sample = Sample(np.zeros((400, 400, 3), np.uint8), [hand_at(170, 170)])
    labels = hand_crops(sample, np.random.default_rng(0), mirror_share=0.0)
    assert [(c.presence, c.right) for c in labels] == [(1, 1), (0, UNKNOWN)]
    assert labels[0].palm_rule in (0, 1) and labels[1].palm_rule == UNKNOWN
    negative = labels[1].box
    assert negative[2] <= sample.hands[0].box[0] + 1 or negative[0] >= sample.hands[0].box[2] - 1 \
        or negative[3] <= sample.hands[0].box[1] + 1 or negative[1] >= sample.hands[0].box[3] - 1
    crowded = np.array([[0, 0, 400, 400]], np.float32)
    assert slid_off(sample.hands[0].box, (400, 400), crowded, np.random.default_rng(0)) is None


def test_auc_counts_ties_half():
    assert auc(np.array([0.9, 0.8]), np.array([0.1, 0.2])) == 1.0
    assert auc(np.array([0.5]), np.array([0.5])) == 0.5
    assert np.isnan(auc(np.array([]), np.array([0.1])))


def test_the_stage_writes_weights_with_heads_and_the_same_trunk(tmp_path):
    from training.hand_heads.cli import main

    torch.manual_seed(2)
    source = save_weights(tmp_path / "lm.pt", LandmarkNet(**TINY), "landmarks",
                          {"stages": ["earlier"], "operating_point": {"tracking_confidence": 0.4}})
    photos = tmp_path / "photos"
    photos.mkdir()
    for i in range(20):
        cv2.imwrite(str(photos / f"p{i}.jpg"), np.random.default_rng(i).integers(0, 255, (120, 160, 3), np.uint8))
    out = tmp_path / "heads" / "lm-heads.pt"
    assert main(["--weights", str(source), "--out", str(out), "--data", "synth-frames:3:0",
                 "--data", f"backgrounds:{photos}:all", "--val-data", "synth-frames:2:1",
                 "--val-data", f"backgrounds:{photos}:all", "--epochs", "2", "--limit", "6"]) == 0
    written, meta = load_weights(out, expected_kind="landmarks")
    original, _ = load_weights(source)
    assert written.arch["hand_heads"] is True and written.arch["side_output"] == "back"
    for key, value in original.state_dict().items():
        assert torch.equal(written.state_dict()[key], value), key
    assert meta["stages"][0] == "earlier" and "hand_heads" in meta["stages"][1]
    assert meta["operating_point"]["tracking_confidence"] == meta["hand_heads"]["presence_threshold"]["threshold"]
    assert (tmp_path / "heads" / "lm-heads-heads.png").is_file()
    assert 0.0 <= meta["hand_heads"]["val"]["labels_palm_rule"] <= 1.0
    assert 0.0 <= meta["hand_heads"]["val"]["back_accuracy"] <= 1.0


def test_the_stage_refuses_to_overwrite_its_input(tmp_path, capsys):
    from training.hand_heads.cli import main

    source = save_weights(tmp_path / "lm.pt", LandmarkNet(**TINY), "landmarks", {})
    assert main(["--weights", str(source), "--out", str(source), "--data", "x", "--val-data", "y"]) == 2
    assert "--out" in capsys.readouterr().err
    assert main(["--weights", str(source), "--out", str(tmp_path / "o.pt"), "--data", "x", "--val-data", "y",
                 "--camera-effects", "1.5"]) == 2
    assert "--camera-effects is a share" in capsys.readouterr().err


def test_camera_effects_change_a_share_of_the_crops_and_nothing_else():
    from training.hand_heads.fit import degraded

    crop = np.random.default_rng(0).integers(0, 255, (3, 64, 64), np.uint8)
    rng = np.random.default_rng(1)
    assert degraded(crop, rng, 0.0) is crop
    changed = [degraded(crop, rng, 1.0) for _ in range(4)]
    assert all(c.shape == crop.shape and c.dtype == np.uint8 for c in changed)
    assert sum(not np.array_equal(c, crop) for c in changed) >= 3


def test_the_campaign_retrains_heads_only_for_weights_that_have_them(tmp_path):
    from training.campaign.cli import has_hand_heads
    from training.campaign.recipe import HEADS_BACKGROUND_WINDOWS, CampaignConfig, hand_heads_command

    with_heads = save_weights(tmp_path / "a.pt", LandmarkNet(**TINY, hand_heads=True), "landmarks", {})
    without = save_weights(tmp_path / "b.pt", LandmarkNet(**TINY), "landmarks", {})
    assert has_hand_heads(with_heads) and not has_hand_heads(without)
    config = CampaignConfig(distilled=tmp_path / "d", backgrounds=tmp_path / "bg", seed=7)
    command = hand_heads_command(config, with_heads, tmp_path / "out.pt")
    pairs = {command[i]: command[i + 1] for i in range(3, len(command) - 1, 2)}
    assert command[2] == "training.hand_heads" and pairs["--weights"] == str(with_heads)
    assert f"labels:{tmp_path / 'd' / 'val'}" in command and f"backgrounds:{tmp_path / 'bg'}:test" in command
    assert pairs["--seed"] == "7" and f"labels:{tmp_path / 'd' / 'train'}" in command
    assert pairs["--per-background"] == str(HEADS_BACKGROUND_WINDOWS)
    assert "--exports" not in command
    assert hand_heads_command(config, with_heads, tmp_path / "out.pt", tmp_path / "e")[-2:] == ["--exports",
                                                                                                str(tmp_path / "e")]
    balanced = hand_heads_command(replace(config, balance_views=True), with_heads, tmp_path / "out.pt")
    assert f"labels-by-source:{tmp_path / 'd' / 'train'}:1:views" in balanced


def test_handedness_is_measured_from_the_back_output_and_the_networks_own_landmarks():
    from training.hand_heads.fit import CodedCrops, figures

    class Said(torch.nn.Module):
        """Heads that give fixed logits, one row per crop."""

        def __init__(self, logits):
            super().__init__()
            self.logits = torch.tensor(logits)

        def forward(self, codes):
            return self.logits[:len(codes)]

    right, palm_rule = torch.tensor([1, 0, 1, UNKNOWN]), torch.tensor([1, 1, 0, UNKNOWN])
    crops = CodedCrops(torch.zeros(4, 1, 8, 8), torch.tensor([1, 1, 1, 0]), right, palm_rule, palm_rule.clone(),
                       torch.zeros(4, dtype=torch.bool))
    assert crops.back.tolist() == [0, 1, 1, UNKNOWN]
    exact = figures(Said([[5.0, -5.0], [5.0, 5.0], [5.0, 5.0], [-5.0, 0.0]]), crops)
    assert exact["handedness_agreement"] == 1.0 and exact["back_accuracy"] == 1.0 and exact["presence_auc"] == 1.0
    wrong_landmarks = CodedCrops(crops.codes, crops.presence, right, palm_rule, torch.tensor([0, 0, 1, UNKNOWN]),
                                 crops.from_pipeline)
    misled = figures(Said([[5.0, -5.0], [5.0, 5.0], [5.0, 5.0], [-5.0, 0.0]]), wrong_landmarks)
    assert misled["back_accuracy"] == 1.0 and misled["handedness_agreement"] == 0.0


class FixedDetections:
    """A detector that finds the same boxes in every frame, best first."""

    def __init__(self, boxes):
        from runtime.detector import Detection

        self.found = [Detection(np.asarray(box, np.float32), 0.9 - 0.1 * i) for i, box in enumerate(boxes)]

    def detect(self, frame):
        return list(self.found)


def test_detections_on_a_hand_are_hands_those_off_every_hand_are_not_and_the_rest_give_nothing(heads_export):
    from training.hand_heads.pipeline_crops import open_pipeline, pipeline_crops

    pipeline = open_pipeline(heads_export, threads=1)
    pipeline.refine = False
    keypoints = np.column_stack([np.linspace(110, 150, 21), np.linspace(60, 100, 21)]).astype(np.float32)
    hand = HandAnnotation(keypoints, np.ones(21, bool), np.array([100, 50, 160, 110], np.float32), "right")
    sample = Sample(np.zeros((240, 320, 3), np.uint8), [hand])
    on_hand, beside, far = [102, 52, 162, 112], [140, 50, 200, 110], [220, 150, 300, 230]
    pipeline.detector = FixedDetections([on_hand, beside, far])
    labels = pipeline_crops(pipeline, sample, np.random.default_rng(0), mirror_share=0.0)
    assert [label.presence for label in labels] == [1, 0]
    assert labels[0].right == 1 and labels[1].right == UNKNOWN
    assert np.allclose(labels[0].box, on_hand) and np.allclose(labels[1].box, far)
    mirrored = pipeline_crops(pipeline, sample, np.random.default_rng(0), mirror_share=1.0)
    assert mirrored[0].mirror and mirrored[0].right == 0
    empty = pipeline_crops(pipeline, Sample(sample.image, []), np.random.default_rng(0), mirror_share=0.0)
    assert [label.presence for label in empty] == [0, 0, 0]


def test_a_turned_region_is_cropped_turned():
    from runtime.tracking import TurnedBox, region_crop
    from training.hand_heads.crops import CropLabel, crop_pixels

    box, angle = region_crop(TurnedBox(np.array([40, 40, 120, 120], np.float32), 90.0))
    assert angle == 90.0 and box.tolist() == [40, 40, 120, 120]
    assert region_crop(np.array([1, 2, 3, 4]))[1] == 0.0
    image = np.zeros((160, 160, 3), np.uint8)
    image[40:80, 40:120] = 255
    upright = crop_pixels(image, CropLabel(box, False, 0, UNKNOWN))
    turned = crop_pixels(image, CropLabel(box, False, 0, UNKNOWN, angle_deg=angle))

    def difference(a, b):
        return np.abs(a.astype(int) - b).mean()

    quarter_turned = min(difference(np.rot90(upright, k, axes=(1, 2)), turned) for k in (1, 3))
    assert difference(upright, turned) > 20 and quarter_turned < 0.05 * difference(upright, turned)


def test_the_stage_adds_the_crops_of_the_exported_detector_and_checks_the_trunk(heads_export, tmp_path, capsys,
                                                                               monkeypatch):
    from training.hand_heads import pipeline_crops
    from training.hand_heads.cli import main

    monkeypatch.setattr(pipeline_crops, "DETECTION_FLOOR", 0.0)

    args = ["--data", "synth-frames:2:0", "--val-data", "synth-frames:2:1", "--epochs", "1", "--limit", "2",
            "--exports", str(heads_export)]
    out = tmp_path / "lm.pt"
    assert main(["--weights", str(heads_export / "landmarks.pt"), "--out", str(out), *args]) == 0
    report = json.loads((tmp_path / "lm-heads.json").read_text())
    assert report["train"]["pipeline_hands"] + report["train"]["pipeline_no_hand"] > 0
    assert "pipeline_presence_auc" in report["val"]
    torch.manual_seed(9)
    other = save_weights(tmp_path / "other.pt", LandmarkNet(hand_heads=True, side_output="back"), "landmarks", {})
    assert main(["--weights", str(other), "--out", str(tmp_path / "o.pt"), *args]) == 2
    assert "is not the trunk of --weights" in capsys.readouterr().err
    assert main(["--weights", str(other), "--out", str(tmp_path / "o.pt"), *args[:-1], str(tmp_path)]) == 2
    assert "not found" in capsys.readouterr().err
