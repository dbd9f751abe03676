"""--resume continues a stopped run exactly: 2 steps + resume 2 steps == 4 straight steps."""

import dataclasses

import pytest
import torch

from test_train_support import TINY_LANDMARKS, ToySource
from training.train_config import CropAugment, TrainConfig
from training.loops.state import ResumeError, check_same_settings
from training.train import train


def tiny_config(out, **changes) -> TrainConfig:
    # 3 steps per epoch, so the resumed part crosses an epoch end (shuffle, validation).
    config = TrainConfig(task="landmarks", data=["toy"], out=str(out), arch=TINY_LANDMARKS,
                         batch_size=2, epochs=5, epoch_size=6, val_size=4, lr_decay_after=0.5,
                         workers=0, threads=1, log_every=1, checkpoint_every=0, progress=False)
    return dataclasses.replace(config, **changes)


def run(config):
    return train(config, ToySource(20, seed=1), ToySource(4, seed=2))


def final_state(out):
    return torch.load(out / "checkpoint.pt", weights_only=False)


def test_two_steps_then_resume_two_steps_equals_four_straight_steps(tmp_path):
    run(tiny_config(tmp_path / "straight", max_steps=4))
    run(tiny_config(tmp_path / "split", max_steps=2))
    run(tiny_config(tmp_path / "split", max_steps=4, resume=True))
    straight, split = final_state(tmp_path / "straight"), final_state(tmp_path / "split")
    assert straight["step"] == split["step"] == 4
    assert (straight["epoch"], straight["batch_in_epoch"]) == (split["epoch"], split["batch_in_epoch"]) == (1, 1)
    for name, tensor in straight["model"].items():
        assert torch.equal(tensor, split["model"][name]), name
    for a, b in zip(straight["optimizer"]["state"].values(), split["optimizer"]["state"].values()):
        assert torch.equal(a["exp_avg"], b["exp_avg"]) and torch.equal(a["exp_avg_sq"], b["exp_avg_sq"])
    assert straight["scheduler"] == split["scheduler"]
    steps = [line.split(",")[0] for line in (tmp_path / "split" / "log.csv").read_text().splitlines()[1:]]
    assert steps == [line.split(",")[0] for line in
                     (tmp_path / "straight" / "log.csv").read_text().splitlines()[1:]]


def test_resume_refuses_other_settings_and_a_missing_checkpoint(tmp_path):
    with pytest.raises(ResumeError, match="no checkpoint"):
        run(tiny_config(tmp_path / "none", resume=True))
    run(tiny_config(tmp_path / "run", max_steps=1))
    with pytest.raises(ResumeError, match="--lr: checkpoint 0.01, now 0.002"):
        run(tiny_config(tmp_path / "run", lr=0.002, max_steps=2, resume=True))
    (tmp_path / "run" / "checkpoint.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(ResumeError, match="cannot read"):
        run(tiny_config(tmp_path / "run", max_steps=2, resume=True))


def test_settings_added_after_a_checkpoint_count_as_their_defaults():
    config = tiny_config("unused")
    saved = config.to_dict()
    del saved["focal_gamma"]  # as if the checkpoint predates this setting
    check_same_settings(saved, config)
    with pytest.raises(ResumeError, match="--focal-gamma: checkpoint 2.0, now 1.0"):
        check_same_settings(saved, dataclasses.replace(config, focal_gamma=1.0))


OLD_FLAT_CONFIG = {
    "task": "landmarks", "data": ["toy"], "val_data": [], "out": "OUT", "resume": False, "overwrite": False,
    "arch": TINY_LANDMARKS, "init_weights": "", "epochs": 5, "batch_size": 2, "lr": 0.01,
    "lr_decay_after": 0.5, "lr_decay": 0.9, "warmup_steps": 0, "weight_decay": 0.0, "grad_clip": 0.0,
    "epoch_size": 6, "val_size": 4, "max_steps": 0, "seed": 0, "heatmap_sigma": 2.0,
    "heatmap_foreground_weight": 10.0, "invisible_weight": 0.0, "pck_threshold": 0.2,
    "aug_scale": 0.25, "aug_rotation": 30.0, "aug_shift": 0.1, "aug_flip": 0.5, "aug_color": 0.3,
    "aug_blur": 0.2, "aug_camera": 0.0, "det_crop_min": 0.3, "det_crop_max": 1.2, "det_plain_prob": 0.25,
    "det_min_visible": 0.4, "det_zoom_prob": 0.0, "det_zoom_fill_min": 0.6, "det_zoom_fill_max": 1.0,
    "det_mosaic_prob": 0.0, "iou_positive": 0.5, "cls_loss": "hnm", "neg_pos_ratio": 3.0,
    "focal_gamma": 2.0, "focal_alpha": 0.25, "box_weight": 1.0, "device": "auto", "threads": 1,
    "workers": 0, "channels_last": True, "amp": True, "cpu_amp": False, "checkpoint_every": 0,
    "log_every": 1, "progress": False,
}
"""tiny_config's settings as the code before the nested augmentations saved them: one flat
dict with an aug_* / det_* key per augmentation setting."""


def test_a_run_saved_with_the_old_flat_config_resumes(tmp_path):
    out = tmp_path / "run"
    run(tiny_config(out, max_steps=1))
    checkpoint = final_state(out)
    checkpoint["config"] = {**OLD_FLAT_CONFIG, "out": str(out), "max_steps": 1}
    torch.save(checkpoint, out / "checkpoint.pt")
    assert TrainConfig.from_dict(checkpoint["config"]) == tiny_config(out, max_steps=1)
    with pytest.raises(ResumeError, match="--aug-rotation: checkpoint 30.0, now 10.0"):
        run(dataclasses.replace(tiny_config(out, max_steps=2, resume=True),
                                crop_augment=CropAugment(rotation=10.0)))
    run(tiny_config(out, max_steps=2, resume=True))
    assert final_state(out)["step"] == 2
