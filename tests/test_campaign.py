"""The training campaign: its commands, its clock, its model-card log, and one whole tiny campaign."""

import csv
from dataclasses import replace
import json
import sys
import time

import cv2
import numpy as np
import pytest
import torch

from models.checkpoint import newest_weights, read_checkpoint, save_weights
from models.registry import build_model
from test_train_support import TINY_DETECTOR, TINY_LANDMARKS
from training.campaign.card import CAMPAIGN_HEADING, append_row
from runtime.errors import InputError
from training.campaign.cli import main, run_campaign
from training.campaign.jobs import TrainingJob, run_until, training_figures
from training.campaign.recipe import CampaignConfig, train_command
from training.datasets import open_dataset
from training.labels_json import write_labels


def test_train_command_uses_the_mix_the_selection_set_and_the_shipped_weights(tmp_path):
    config = CampaignConfig(run_dir=tmp_path / "run", distilled=tmp_path / "d", backgrounds=tmp_path / "bg",
                            max_steps=7, resume=True, lr_scale=1.0, fold_bn=False, freeze_early=False,
                            rotations=0.0)
    command = train_command("detector", config, tmp_path / "detector-x.pt")
    text = " ".join(command)
    assert command[1:4] == ["-m", "training.train", "detector"]
    assert f"--data labels:{tmp_path / 'd' / 'train'}@0.5" in text and "synth-frames" not in text
    assert f"--data paste:{tmp_path / 'd' / 'train'}:{tmp_path / 'bg'}:10000000:6@0.2857" in text
    assert f"--data backgrounds:{tmp_path / 'bg'}@0.2143" in text
    assert f"--val-data labels:{tmp_path / 'd' / 'val'} --val-data backgrounds:{tmp_path / 'bg'}:val" in text
    assert f"--init-weights {tmp_path / 'detector-x.pt'}" in text and f"--out {tmp_path / 'run' / 'detector'}" in text
    assert "--max-steps 7" in text and command[-1] == "--resume"
    landmarks = " ".join(train_command("landmarks", config, tmp_path / "lm.pt"))
    assert "--cpu-amp" in landmarks and "backgrounds:" not in landmarks.split("--val-data", 1)[1]
    assert "--negative-share" not in landmarks
    joint = " ".join(train_command("landmarks", config, tmp_path / "lm.pt", hand_heads=True))
    assert "--negative-share 0.2" in joint and f"--data backgrounds:{tmp_path / 'bg'}@0.05" in joint
    assert "--lr 0.0003 " in text
    gentle = " ".join(train_command("detector", replace(config, lr_scale=0.25), tmp_path / "detector-x.pt"))
    assert "--lr 7.5e-05 " in gentle and "--fold-bn" not in gentle
    assert "--fold-bn" in train_command("landmarks", replace(config, fold_bn=True), tmp_path / "lm.pt")
    assert "--freeze-early" not in text
    assert "--freeze-early" in train_command("detector", replace(config, freeze_early=True), tmp_path / "d.pt")
    defaults = replace(config, lr_scale=None)
    assert "--lr 3e-05 " in " ".join(train_command("detector", defaults, tmp_path / "detector-x.pt"))
    assert "--lr 4.95e-05 " in " ".join(train_command("landmarks", defaults, tmp_path / "lm.pt"))
    balanced = " ".join(train_command("landmarks", replace(config, source_power=0.5), tmp_path / "lm.pt"))
    assert f"--data labels-by-source:{tmp_path / 'd' / 'train'}:0.5@0.525" in balanced
    assert f"--data synth-crops:10000000:6:{tmp_path / 'bg'}@0.475" in balanced
    views = " ".join(train_command("detector", replace(config, balance_views=True), tmp_path / "detector-x.pt"))
    assert f"--data labels-by-source:{tmp_path / 'd' / 'train'}:1:views@" in views
    assert "--det-quarter-turn" not in text
    turned = " ".join(train_command("detector", replace(config, rotations=0.3), tmp_path / "detector-x.pt"))
    assert f"--data paste:{tmp_path / 'd' / 'train'}:{tmp_path / 'bg'}:10000000:6:0.3@0.2857" in turned
    assert "--det-quarter-turn 0.3" in turned
    turned_crops = " ".join(train_command("landmarks", replace(config, rotations=0.3), tmp_path / "lm.pt"))
    assert "--aug-quarter-turn 0.3" in turned_crops and "--det-quarter-turn" not in turned_crops


def test_the_synthetic_share_sets_each_mix_and_the_rest_keeps_its_proportions(tmp_path):
    config = CampaignConfig(distilled=tmp_path / "d", backgrounds=tmp_path / "bg", synthetic_share=0.3, rotations=0.0)
    detector = " ".join(train_command("detector", config, tmp_path / "detector-x.pt"))
    assert f"--data synth-frames:10000000:6:{tmp_path / 'bg'}@0.3" in detector
    assert f"--data labels:{tmp_path / 'd' / 'train'}@0.35" in detector
    assert f"--data backgrounds:{tmp_path / 'bg'}@0.15" in detector and ":6@0.2 " in detector
    joint = " ".join(train_command("landmarks", replace(config, synthetic_share=0.0), tmp_path / "lm.pt",
                                   hand_heads=True))
    assert "synth-crops" not in joint and f"--data labels:{tmp_path / 'd' / 'train'}@0.95" in joint
    assert f"--data backgrounds:{tmp_path / 'bg'}@0.05" in joint


def test_the_follow_confidence_is_chosen_on_the_videos_of_the_training_sources(tmp_path):
    from training.campaign.recipe import follow_command, training_videos

    source, held_out = tmp_path / "src", tmp_path / "held_out"
    for folder in (source, held_out):
        (folder / "clips").mkdir(parents=True)
        (folder / "clips" / "a.mp4").write_bytes(b"")
        (folder / "b.jpg").write_bytes(b"")
    (tmp_path / "d" / "train").mkdir(parents=True)
    (tmp_path / "d" / "train" / "info.json").write_text(json.dumps({"config": {"sources": [str(source)]}}))
    config = CampaignConfig(distilled=tmp_path / "d", run_dir=tmp_path / "run")
    assert training_videos(config) == [source / "clips" / "a.mp4"]
    assert training_videos(CampaignConfig(distilled=tmp_path / "none")) == []
    command = follow_command(config, tmp_path / "lm.pt", training_videos(config))
    assert command[1:3] == ["-m", "training.calibrate_follow"] and command[-1] == str(source / "clips" / "a.mp4")
    assert f"--write-weights {tmp_path / 'lm.pt'}" in " ".join(command)


def test_the_clock_stops_a_job_that_runs_too_long(tmp_path):
    script = "import signal, sys, time\nsignal.signal(signal.SIGTERM, lambda *a: sys.exit(0))\ntime.sleep(60)\n"
    job = TrainingJob("landmarks", [sys.executable, "-c", script], tmp_path / "job.log")
    began = time.time()
    codes = run_until([job], time.time() + 1.5, say=lambda *_: None)
    assert codes == {"landmarks": 0} and time.time() - began < 30
    assert (tmp_path / "job.log").read_text().startswith("$ ")


def test_training_figures_read_the_run_log(tmp_path):
    with open(tmp_path / "log.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["step", "epoch", "lr", "train_loss", "val_loss", "val_metric", "images_per_s", "elapsed_s"])
        writer.writerow([10, 0.1, 1e-4, 1.0, "", "", 10.0, 30.0])
        writer.writerow([20, 0.2, 1e-4, 1.0, 0.5, 0.71, 14.0, 60.0])
        writer.writerow([30, 0.3, 1e-4, 1.0, 0.5, 0.69, 12.0, 120.0])
    figures = training_figures(tmp_path)
    assert figures["steps"] == 30 and figures["images_per_s"] == 12.0 and figures["minutes"] == 2.0
    assert figures["best_val_metric"] == 0.71 and figures["best_step"] == 20
    assert training_figures(tmp_path / "none")["steps"] == 0


def summary(shipped):
    return {"date": "2026-12-15", "shipped": shipped,
            "training": {"landmarks": {"steps": 100, "minutes": 60.0, "images_per_s": 17.0}},
            "selection": {"landmarks": {"shipped_score": 0.85, "candidate_score": 0.87}},
            "report": {"real_val": {"detector_ap@0.5": 0.5, "pipeline": {"hands": 12, "hands_found": 9,
                                                                          "pck@0.2_box": 0.7}}}}


def test_card_rows_append_under_their_heading(tmp_path):
    card = tmp_path / "README.md"
    card.write_text("# Card\n\nintro\n")
    append_row(card, summary(["models/weights/landmarks-campaign-20261215.pt"]))
    append_row(card, summary([]))
    text = card.read_text()
    assert text.count(CAMPAIGN_HEADING) == 1 and text.startswith("# Card\n\nintro\n")
    rows = [line for line in text.splitlines() if line.startswith("| 2026-12-15")]
    assert len(rows) == 2
    assert "landmarks-campaign-20261215.pt" in rows[0] and "nothing (no gain)" in rows[1]
    assert "9 of 12 / 0.700 / 0.500" in rows[0] and "0.850 -> 0.870" in rows[0]
    card.write_text(text + "\n## Later section\n\ntext\n")
    append_row(card, summary([]))
    later = card.read_text()
    assert later.index("| 2026-12-15") < later.index("## Later section")
    assert later.split("## Later section")[0].count("| 2026-12-15") == 3


def test_a_pair_whose_calibrated_pipeline_is_not_better_is_named_as_not_kept(tmp_path):
    card = tmp_path / "README.md"
    gate = {"replaced_f1": 0.9455, "new_f1": 0.943, "min_gain": 0.0, "kept": False}
    append_row(card, {**summary([]), "pipeline_gate": gate, "not_kept": ["w/landmarks-campaign-20261224.pt"]})
    row = card.read_text().splitlines()[-1]
    assert "calibrated pipeline F1 0.9455 -> 0.9430" in row
    assert "nothing: landmarks-campaign-20261224.pt not kept" in row


def test_the_pipeline_gate_keeps_only_a_better_calibrated_pair(tmp_path):
    from training.campaign.pipeline_gate import calibrate_command, calibrated_f1, keeps_new_pair, put_back, set_aside

    assert keeps_new_pair(0.951, 0.9455, 0.002) and not keeps_new_pair(0.946, 0.9455, 0.002)
    assert not keeps_new_pair(None, 0.9, 0.0) and keeps_new_pair(0.9, None, 0.0) and keeps_new_pair(None, None, 0.0)
    report = tmp_path / "calibration.json"
    assert calibrated_f1(report) is None
    report.write_text(json.dumps({"score_threshold": {"chosen": {"f1": 0.8}}, "pipeline": {"chosen": {"f1": 0.9}}}))
    assert calibrated_f1(report) == 0.9
    report.write_text(json.dumps({"score_threshold": {"chosen": {"f1": 0.8}}, "pipeline": {}}))
    assert calibrated_f1(report) == 0.8
    report.write_text(json.dumps({"score_threshold": {"error": "no true positive"}}))
    assert calibrated_f1(report) is None
    command = calibrate_command("py", tmp_path / "e", ["labels:v", "backgrounds:b:val"], report, [tmp_path / "d.pt"])
    assert command[:3] == ["py", "-m", "training.calibrate"] and command.count("--data") == 2
    assert command[command.index("--write-weights") + 1] == str(tmp_path / "d.pt")
    assert "--write-weights" not in calibrate_command("py", tmp_path / "e", [], report)
    weights = tmp_path / "landmarks-old.pt"
    weights.write_bytes(b"w")
    moved = set_aside(weights, tmp_path / "replaced")
    assert moved == tmp_path / "replaced" / "landmarks-old.pt" and moved.read_bytes() == b"w" and not weights.exists()
    new = tmp_path / "landmarks-new.pt"
    new.write_bytes(b"n")
    put_back({"landmarks": moved}, {"landmarks": new}, {"landmarks": weights}, tmp_path / "not_kept")
    assert weights.read_bytes() == b"w" and not new.exists() and (tmp_path / "not_kept" / new.name).read_bytes() == b"n"


def test_card_rows_name_the_recipe_settings_of_the_networks_trained(tmp_path):
    card = tmp_path / "README.md"
    config = CampaignConfig(networks=("landmarks",), lr_scale=0.05, source_power=0.5, rotations=0.0)
    append_row(card, {**summary([]), "recipe": config.recipe()})
    assert "(recipe: landmarks synthetic share 0.475, lr x0.05; sources by size ** 0.5)" in card.read_text()
    config = CampaignConfig(networks=("detector",), synthetic_share=0.0, rotations=0.0)
    described = {**summary([]), "recipe": json.loads(json.dumps(config.recipe())),
                 "training": {"detector": {"steps": 10, "minutes": 1.0, "images_per_s": 9.0}}}
    append_row(card, described)
    assert "(recipe: detector synthetic share 0, lr x0.1; sources by size)" in card.read_text()
    append_row(card, {**described, "recipe": replace(config, source_power=0.5, balance_views=True).recipe()})
    assert "sources by size ** 0.5, backs of hands as often as palms)" in card.read_text()
    append_row(card, {**described, "recipe": CampaignConfig(networks=("detector",), synthetic_share=0.0).recipe()})
    assert "sources by size, inputs and pasted hands turned with probability 0.3)" in card.read_text()


def test_missing_data_is_reported_before_anything_runs(tmp_path, capsys):
    assert main(["--distilled", str(tmp_path / "nothing"), "--minutes", "1"]) == 2
    assert "make distill" in capsys.readouterr().err
    assert main(["--minutes", "0"]) == 2
    assert main(["--distilled", str(tmp_path / "nothing"), "--source-power", "2"]) == 2
    assert "--source-power must be in [0, 1]" in capsys.readouterr().err
    assert main(["--distilled", str(tmp_path / "nothing"), "--rotations", "1.5"]) == 2
    assert "--rotations must be a probability" in capsys.readouterr().err
    assert main(["--distilled", str(tmp_path / "nothing"), "--synthetic-share", "0.95"]) == 2
    assert "--synthetic-share must be in [0, 0.95)" in capsys.readouterr().err


def labelled_folder(folder, spec, count):
    folder.mkdir(parents=True)
    dataset = open_dataset(spec)
    pairs = []
    for i in range(count):
        sample = dataset[i]
        cv2.imwrite(str(folder / f"{i}.jpg"), sample.image)
        pairs.append((sample, f"{i}.jpg"))
    write_labels(folder, pairs, {"generator": "test"})


def tiny_campaign(tmp_path, **settings) -> tuple[CampaignConfig, dict]:
    """A campaign over tiny old weights (the landmarks with hand heads) and tiny data: (its
    config with settings, the old files' operating points)."""
    weights = tmp_path / "weights"
    weights.mkdir()
    torch.manual_seed(0)
    points = {"detector": {"score_threshold": 0.3}, "landmarks": {"tracking_confidence": 0.4}}
    heads = {"hand_heads": True, "side_output": "back"}
    for kind, arch in (("detector", TINY_DETECTOR), ("landmarks", {**TINY_LANDMARKS, **heads})):
        save_weights(weights / f"{kind}-old.pt", build_model(kind, **arch), kind,
                     {"data": ["synth"], "steps": 1, "operating_point": points[kind]})
    distilled = tmp_path / "distilled"
    for split, seed in (("train", 1), ("val", 2), ("test", 3)):
        labelled_folder(distilled / split, f"synth-frames:3:{seed}", 3)
    backgrounds = tmp_path / "backgrounds"
    backgrounds.mkdir()
    rng = np.random.default_rng(0)
    for i in range(80):  # enough for every split (training/datasets/backgrounds.py)
        cv2.imwrite(str(backgrounds / f"bg{i}.jpg"), rng.integers(0, 255, (30, 40, 3), dtype=np.uint8))
    card = tmp_path / "README.md"
    card.write_text("# Card\n")
    config = CampaignConfig(minutes=10, max_steps=2, min_gain=-10.0, run_dir=tmp_path / "run", weights_dir=weights,
                            card=card, exports=tmp_path / "exports", distilled=distilled, backgrounds=backgrounds,
                            real_val=tmp_path / "no_real_val", held_out_videos=tmp_path / "no_videos",
                            synthetic_report_size=(3, 3), workers=0, **settings)
    return config, points


@pytest.mark.slow
def test_a_whole_tiny_campaign_trains_ships_calibrates_reports_and_logs(tmp_path):
    config, points = tiny_campaign(tmp_path)
    weights, card, distilled, backgrounds = config.weights_dir, config.card, config.distilled, config.backgrounds
    result = run_campaign(config, say=lambda *_: None)
    assert sorted(result["selection"]) == ["detector", "landmarks"]
    assert all(entry["improved"] for entry in result["selection"].values())  # min_gain -10: always ships
    for kind in ("detector", "landmarks"):
        shipped = newest_weights(kind, weights)
        assert shipped.name.startswith(f"{kind}-campaign-") and not (weights / f"{kind}-old.pt").exists()
        meta = read_checkpoint(shipped, mmap=True)["meta"]
        assert len(meta["stages"]) >= 1
        if not result["calibration"]["calibrated"]:  # an untrained tiny detector finds no hand to calibrate on
            expected = (points[kind] if kind == "detector"  # the refitted heads' threshold for the landmarks
                        else {"tracking_confidence": meta["hand_heads"]["presence_threshold"]["threshold"]})
            assert meta["operating_point"] == expected
    assert (config.exports / "fasthand_detector.onnx").is_file()
    assert (config.run_dir / "hand_heads" / "exports" / "fasthand_landmarks.onnx").is_file()
    landmark_stages = read_checkpoint(newest_weights("landmarks", weights), mmap=True)["meta"]["stages"]
    assert "--exports" in landmark_stages[-1] and "heads on a frozen trunk" in landmark_stages[-1]
    assert set(result["report"]) == {"test", "synthetic_crops", "synthetic_frames", "backgrounds_test"}
    assert result["report"]["test"]["pipeline"]["hands"] >= 1
    assert 0.0 <= result["report"]["backgrounds_test"]["pipeline_frames_with_false_hand"] <= 1.0
    assert json.loads((config.run_dir / "campaign.json").read_text())["shipped"] == result["shipped"]
    assert result["pipeline_gate"]["kept"] and not (config.run_dir / "replaced" / "detector-old.pt").exists()
    assert CAMPAIGN_HEADING in card.read_text() and "detector-campaign-" in card.read_text()
    with pytest.raises(InputError, match="no shipped"):
        run_campaign(CampaignConfig(weights_dir=tmp_path / "empty", distilled=distilled, backgrounds=backgrounds,
                                    run_dir=tmp_path / "run2"), say=lambda *_: None)


@pytest.mark.slow
def test_a_new_detector_alone_gets_the_hand_heads_refitted_on_its_detections(tmp_path):
    config, _ = tiny_campaign(tmp_path, networks=("detector",))
    result = run_campaign(config, say=lambda *_: None)
    landmarks = newest_weights("landmarks", config.weights_dir)
    assert landmarks.name.startswith("landmarks-campaign-") and str(landmarks) in result["shipped"]
    assert not (config.weights_dir / "landmarks-old.pt").exists()
    stages = read_checkpoint(landmarks, mmap=True)["meta"]["stages"]
    assert "--exports" in stages[-1] and "heads on a frozen trunk" in stages[-1]
    assert result["pipeline_gate"]["kept"] and not list((config.run_dir / "replaced").glob("*.pt"))


@pytest.mark.slow
@pytest.mark.parametrize("network", ["detector", "landmarks"])
def test_a_pair_not_kept_leaves_the_weights_as_they_were(tmp_path, network, monkeypatch):
    from training.campaign import cli

    monkeypatch.setattr(cli, "keeps_new_pair", lambda *_: False)  # tiny untrained pairs cannot be calibrated
    config, _ = tiny_campaign(tmp_path, networks=(network,))
    before = {path.name: path.read_bytes() for path in config.weights_dir.glob("*.pt")}
    result = run_campaign(config, say=lambda *_: None)
    assert not result["pipeline_gate"]["kept"] and result["shipped"] == []
    assert {path.name: path.read_bytes() for path in config.weights_dir.glob("*.pt")} == before
