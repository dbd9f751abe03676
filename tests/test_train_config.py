"""TrainConfig: the paper's defaults, one explained option per setting, the lr schedule."""

import pytest
import torch

from training.train_config import (ConfigError, CropAugment, FrameAugment, TrainConfig, build_parser,
                             flat_fields, parse_config)
from training.loops import tasks
from training.loops.tasks import LandmarkTask, autocast
from training.train import lr_factor


def test_defaults_are_the_papers_recipe():
    config = parse_config(["landmarks", "--data", "synth-crops:10"])
    assert (config.lr, config.batch_size, config.epochs, config.lr_decay_after) == (1e-2, 64, 50, 3.0)
    assert config.heatmap_sigma == 2.0 and config.data == ["synth-crops:10"]


def test_every_setting_has_an_explained_command_line_option():
    text = build_parser().format_help()
    for name, (_, f) in flat_fields().items():
        assert len(f.metadata["help"]) > 15, name
        if name != "task":
            assert "--" + name.replace("_", "-") in text


def test_repeated_data_options_accumulate_and_json_arch_parses():
    config = parse_config(["detector", "--data", "a:1@0.7", "--data", "b:2@0.3",
                           "--arch", '{"width": 0.35}', "--no-channels-last", "--cls-loss", "focal"])
    assert config.data == ["a:1@0.7", "b:2@0.3"] and config.arch == {"width": 0.35}
    assert config.task == "detector" and not config.channels_last and config.cls_loss == "focal"


@pytest.mark.parametrize("changes, message", [
    ({"data": []}, "no training data"), ({"aug_flip": 1.5}, "--aug-flip must be in [0, 1]"),
    ({"cls_loss": "hinge"}, "--cls-loss"), ({"det_crop_min": 2.0}, "--det-crop-min"),
])
def test_invalid_settings_name_the_option(changes, message):
    config = TrainConfig.from_dict({"data": ["synth-crops:1"], **changes})
    with pytest.raises(ConfigError, match=message.replace("[", r"\[").replace("]", r"\]")):
        config.validate()


def test_augmentation_options_fill_the_nested_augmentations_and_save_flat():
    config = parse_config(["detector", "--data", "x", "--aug-flip", "0.1", "--aug-scale", "0.5",
                           "--det-zoom-fill-max", "0.9", "--det-mosaic-prob", "0.2"])
    assert config.crop_augment == CropAugment(flip=0.1, scale=0.5)
    assert config.frame_augment == FrameAugment(flip=0.1, zoom_fill_max=0.9, mosaic_prob=0.2)
    saved = config.to_dict()
    assert (saved["aug_flip"], saved["aug_scale"], saved["det_zoom_fill_max"]) == (0.1, 0.5, 0.9)
    assert TrainConfig.from_dict(saved) == config


def test_shared_augmentation_settings_are_saved_from_the_runs_own_network():
    config = TrainConfig(task="landmarks", crop_augment=CropAugment(color=0.0),
                         frame_augment=FrameAugment(color=0.7))
    assert config.augment is config.crop_augment and config.to_dict()["aug_color"] == 0.0


def test_an_unknown_saved_setting_is_named():
    with pytest.raises(ConfigError, match="unknown setting.*aug_warp"):
        TrainConfig.from_dict({"aug_warp": 1.0})


def test_learning_rate_is_constant_for_three_epochs_then_decays_exponentially():
    factor = lr_factor(TrainConfig(lr_decay=0.5, lr_decay_after=3), steps_per_epoch=10)
    assert factor(0) == factor(30) == 1.0
    assert factor(40) == pytest.approx(0.5) and factor(50) == pytest.approx(0.25)
    assert factor(35) == pytest.approx(0.5 ** 0.5)


def test_warmup_rises_linearly_to_the_schedule_then_leaves_it_alone():
    factor = lr_factor(TrainConfig(lr_decay=0.5, lr_decay_after=0, warmup_steps=4), steps_per_epoch=10)
    assert [factor(s) for s in range(3)] == pytest.approx([0.25 * 0.5 ** 0.0, 0.5 * 0.5 ** 0.1, 0.75 * 0.5 ** 0.2])
    assert factor(3) == pytest.approx(0.5 ** 0.3) and factor(20) == pytest.approx(0.25)


@pytest.mark.parametrize("settings, device, expected", [
    ({}, "cpu", None),
    ({"cpu_amp": True}, "cpu", torch.bfloat16),
    ({"amp": True}, "cuda", torch.bfloat16),
    ({"amp": False}, "cuda", None),
])
@pytest.mark.filterwarnings("ignore:CUDA is not available")
def test_bf16_autocast_follows_amp_on_cuda_and_cpu_amp_on_cpu(settings, device, expected, monkeypatch):
    monkeypatch.setattr(tasks, "cpu_has_bf16", lambda: True)
    context = autocast(torch.device(device), TrainConfig(**settings))
    if expected is None:
        assert not isinstance(context, torch.autocast)
    else:
        assert isinstance(context, torch.autocast) and context.fast_dtype == expected


def test_cpu_amp_is_ignored_with_a_warning_on_cpus_without_bfloat16(monkeypatch):
    monkeypatch.setattr(tasks, "cpu_has_bf16", lambda: False)
    tasks.warn_no_bf16.cache_clear()
    with pytest.warns(RuntimeWarning, match="no bfloat16 instructions"):
        context = autocast(torch.device("cpu"), TrainConfig(cpu_amp=True))
    assert not isinstance(context, torch.autocast)


def test_cpu_amp_landmark_step_gives_float32_heatmaps_and_a_finite_loss():
    small = {"stem_channels": 8, "low_channels": 8, "middle_channels": [8, 8, 8],
             "high_channels": [8, 8], "decoder_channels": [8, 8, 8], "repeats": 1}
    task = LandmarkTask(TrainConfig(cpu_amp=True, arch=small), torch.device("cpu"))
    batch = {"image": torch.randint(0, 256, (2, 3, 256, 256), dtype=torch.uint8),
             "keypoints": torch.rand(2, 21, 2) * 256, "visible": torch.ones(2, 21, dtype=torch.bool),
             "presence": torch.ones(2), "right": torch.tensor([1, -1])}
    pred, logits, loss = task._predict_and_loss(task.model, batch, training=True)
    assert logits is None
    assert pred.dtype == torch.float32 and pred.shape == (2, 21, 64, 64)
    assert torch.isfinite(loss)
