"""Contact sheets of training inputs: the augmented items of a training command, labels drawn."""

import cv2

from training.sheets import main


def test_sheets_of_both_networks_are_written_from_training_options(tmp_path):
    for task, spec in (("landmarks", "synth-crops:20:1"), ("detector", "synth-frames:8:1")):
        sheet = tmp_path / f"{task}.png"
        assert main(["--sheet", str(sheet), "--count", "6", task, "--data", spec, "--det-zoom-prob", "0.5",
                     "--det-mosaic-prob", "0.5", "--aug-camera", "0.5"]) == 0
        image = cv2.imread(str(sheet))
        assert image.shape == (256, 6 * 256, 3)


def test_bad_options_are_refused_with_a_reason(tmp_path, capsys):
    assert main(["--sheet", str(tmp_path / "x.jpg"), "landmarks", "--data", "synth-crops:4"]) == 2
    assert "must name a .png" in capsys.readouterr().err
    assert main(["--sheet", str(tmp_path / "x.png"), "landmarks", "--data", "labels:/nonexistent"]) == 2
    assert main(["--sheet", str(tmp_path / "x.png"), "--count", "0", "landmarks", "--data", "synth-crops:4"]) == 2


def test_help_names_the_sheet_options_and_points_to_training(capsys):
    assert main(["--help"]) == 0
    text = capsys.readouterr().out
    assert "--sheet" in text and "--count" in text and "training.train" in text


def test_a_sheet_from_weights_with_hand_heads_shows_their_slid_off_crops(tmp_path):
    """Weights with hand heads make --negative-share valid, as in training (the campaign's
    landmark sheets pass both)."""
    from models.checkpoint import save_weights
    from models.landmark_net import LandmarkNet

    tiny = dict(stem_channels=8, low_channels=8, middle_channels=[8, 8, 8], high_channels=[8, 16],
                decoder_channels=[8, 8, 8], repeats=1)
    weights = save_weights(tmp_path / "lm.pt", LandmarkNet(**tiny, hand_heads=True), "landmarks", {})
    sheet = tmp_path / "heads.png"
    assert main(["--sheet", str(sheet), "--count", "6", "landmarks", "--data", "synth-crops:20:1",
                 "--init-weights", str(weights), "--hand-heads-weight", "1e-3", "--negative-share", "0.2"]) == 0
    assert cv2.imread(str(sheet)).shape == (256, 6 * 256, 3)
