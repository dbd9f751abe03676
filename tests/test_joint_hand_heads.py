"""Joint training of the hand heads with the landmark trunk: handless crops, labels, loss."""

import numpy as np
import pytest
import torch

from models.landmark_net import LandmarkNet
from training.augment import handless_example
from training.loops.examples import LandmarkExamples
from training.loops.tasks import LandmarkTask, hand_heads_loss
from training.negative_crops import background_window, covered_fraction
from training.sample import HandAnnotation, Sample
from training.train_config import ConfigError, CropAugment, TrainConfig

SMALL = {"stem_channels": 8, "low_channels": 8, "middle_channels": [8, 8, 16], "high_channels": [16, 16],
         "decoder_channels": [8, 8, 8], "repeats": 1}


def hand_sample(handedness: str = "right", size: int = 400) -> Sample:
    """A 400x400 image with one 80-pixel hand near its top-left corner."""
    keypoints = np.random.default_rng(0).uniform(40, 120, (21, 2)).astype(np.float32)
    keypoints[0], keypoints[1] = (40, 40), (120, 120)
    hand = HandAnnotation(keypoints=keypoints, visible=np.ones(21, bool), box=np.array([40, 40, 120, 120], np.float32),
                          handedness=handedness)
    return Sample(image=np.full((size, size, 3), 90, np.uint8), hands=[hand])


def test_handless_example_has_no_visible_keypoint():
    example = handless_example(np.zeros((300, 300, 3), np.uint8), np.array([10, 10, 110, 110], np.float32),
                               np.random.default_rng(1))
    assert example.image.shape == (256, 256, 3) and not example.visible.any()
    assert example.handedness == "unknown"


def test_background_window_lies_in_the_image():
    rng = np.random.default_rng(2)
    for _ in range(50):
        box = background_window((640, 480), rng)
        assert box[0] >= 0 and box[1] >= 0 and box[2] <= 640 and box[3] <= 480
        assert box[2] - box[0] == pytest.approx(box[3] - box[1])


def test_examples_mix_hands_and_negatives():
    sources = [hand_sample("right"), Sample(image=np.full((300, 300, 3), 50, np.uint8), hands=[])]
    examples = LandmarkExamples(sources, seed=3, augment=CropAugment(flip=0.0), negative_share=0.5)
    items = [examples[d] for d in range(40)]
    presence = np.array([float(i["presence"]) for i in items])
    right = np.array([int(i["right"]) for i in items])
    assert 0 < presence.sum() < len(items)
    assert (right[presence == 1] == 1).all() and (right[presence == 0] == -1).all()
    for item in items:
        if item["presence"] == 0:
            assert not item["visible"].any()
            box = item["box"].numpy()
            assert covered_fraction(box, sources[0].hands[0].box[None]) < 0.05 or box[2] <= 300


def test_flip_swaps_the_right_label():
    examples = LandmarkExamples([hand_sample("left")], seed=4, augment=CropAugment(flip=1.0))
    assert int(examples[0]["right"]) == 1


def palm_of_right_hand(handedness: str) -> Sample:
    """hand_sample with the index MCP to the right of the pinky MCP seen from the wrist (the
    layout of a right palm facing the camera, or of the back of a left hand)."""
    sample = hand_sample(handedness)
    keypoints = sample.hands[0].keypoints
    keypoints[0], keypoints[5], keypoints[17] = (80, 115), (100, 60), (60, 60)
    return sample


def test_the_back_label_follows_the_layout_and_the_hand_through_flips():
    for flip in (0.0, 1.0):
        augment = CropAugment(flip=flip)
        right_palm = LandmarkExamples([palm_of_right_hand("right")], seed=4, augment=augment)[0]
        left_back = LandmarkExamples([palm_of_right_hand("left")], seed=4, augment=augment)[0]
        assert int(right_palm["back"]) == 0 and int(left_back["back"]) == 1
    unknown = LandmarkExamples([palm_of_right_hand("unknown")], seed=4, augment=None)[0]
    assert int(unknown["back"]) == -1


def test_without_augmentation_there_are_no_negatives():
    examples = LandmarkExamples([hand_sample()], seed=5, augment=None, negative_share=0.9)
    assert all(float(examples[d]["presence"]) == 1 for d in range(10))


def test_hand_heads_loss_ignores_unknown_sides():
    logits = torch.tensor([[5.0, 5.0], [-5.0, 0.0]])
    loss = hand_heads_loss(logits, torch.tensor([1.0, 0.0]), torch.tensor([1, -1]))
    assert float(loss) < 0.05
    wrong = hand_heads_loss(logits, torch.tensor([1.0, 0.0]), torch.tensor([0, -1]))
    assert float(wrong) > 4


def small_task(**settings) -> LandmarkTask:
    config = TrainConfig(task="landmarks", data=["unused"], arch={**SMALL, "hand_heads": True},
                         channels_last=False, **settings)
    return LandmarkTask(config, torch.device("cpu"))


def test_joint_loss_trains_trunk_and_heads():
    task = small_task(negative_share=0.3)
    examples = LandmarkExamples([hand_sample("right"), hand_sample("left")], seed=6, augment=CropAugment(),
                                negative_share=0.3)
    batch = torch.utils.data.default_collate([examples[d] for d in range(6)])
    loss = task.loss(batch)
    loss.backward()
    assert torch.isfinite(loss)
    assert task.model.hand_heads.classify[-1].weight.grad.abs().sum() > 0
    assert task.model.stem[0].weight.grad.abs().sum() > 0


def test_heads_that_train_learn_the_back_of_the_hand():
    legacy = small_task(hand_heads_weight=0.0)
    assert legacy.model.side_output == "handedness" and legacy.model.arch["side_output"] == "handedness"
    task = small_task()
    assert task.model.side_output == "back" and task.model.arch["side_output"] == "back"


def test_validation_reports_handedness_agreement():
    task = small_task()
    examples = LandmarkExamples([hand_sample("right"), hand_sample("left")], seed=7, augment=None)
    loader = torch.utils.data.DataLoader(examples, batch_size=2)
    figures = task.validate(loader)
    assert 0.0 <= figures["handedness_agreement"] <= 1.0 and np.isfinite(figures["val_metric"])


def test_negative_share_needs_hand_heads():
    config = TrainConfig(task="landmarks", data=["unused"], arch=SMALL, negative_share=0.2)
    with pytest.raises(ConfigError, match="--negative-share needs hand heads"):
        LandmarkTask(config, torch.device("cpu"))


def test_plain_network_trains_as_before():
    config = TrainConfig(task="landmarks", data=["unused"], arch=SMALL, channels_last=False)
    task = LandmarkTask(config, torch.device("cpu"))
    assert task.train_module is task.model and isinstance(task.model, LandmarkNet)
    examples = LandmarkExamples([hand_sample()], seed=8, augment=CropAugment())
    batch = torch.utils.data.default_collate([examples[d] for d in range(2)])
    assert torch.isfinite(task.loss(batch))
