"""Copy-paste of real labelled hands onto backgrounds: labels move with the pixels."""

import cv2
import numpy as np
import pytest

from training.datasets import open_dataset
from training.datasets.base import keypoint_box
from training.datasets.paste import hand_mask, paste_hand
from training.labels_json import write_labels
from training.sample import HandAnnotation, Sample


def square_hand(x1, y1, side):
    """A 'hand' whose 21 keypoints sit on a grid inside a square box."""
    xs, ys = np.meshgrid(np.linspace(x1 + 5, x1 + side - 5, 7), np.linspace(y1 + 5, y1 + side - 5, 3))
    keypoints = np.stack([xs.ravel(), ys.ravel()], axis=1)
    return HandAnnotation(keypoints, np.ones(21, bool), [x1, y1, x1 + side, y1 + side], "left")


def test_mask_covers_the_hull_and_fades_outside():
    hand = square_hand(40, 40, 60)
    mask = hand_mask(hand.keypoints, hand.box, (160, 160))
    assert mask.dtype == np.float32 and mask.shape == (160, 160)
    assert mask[70, 70] > 0.99 and mask[5, 5] < 0.01 and mask[150, 70] < 0.01


@pytest.mark.parametrize("flip", [False, True])
def test_pasted_keypoints_land_on_the_pasted_pixels(flip):
    image = np.zeros((120, 160, 3), np.uint8)
    hand = square_hand(50, 30, 60)
    marked = hand.keypoints[3]
    cv2.circle(image, tuple(np.round(marked).astype(int)), 2, (255, 255, 255), -1)
    canvas = np.zeros((200, 300, 3), np.uint8)
    pasted = paste_hand(canvas, image, hand, 2.0, (10.0, 5.0), flip)
    assert pasted.handedness == ("right" if flip else "left")
    bright = np.argwhere(canvas[..., 0] > 128)
    np.testing.assert_allclose(bright.mean(axis=0)[::-1], pasted.keypoints[3], atol=1.0)
    np.testing.assert_allclose(pasted.box, [110.0, 65.0, 230.0, 185.0])


@pytest.mark.parametrize("angle, flip", [(90.0, False), (-37.0, True), (180.0, False)])
def test_turned_hands_keep_their_keypoints_on_their_pixels_and_a_keypoint_box(angle, flip):
    image = np.zeros((120, 160, 3), np.uint8)
    hand = square_hand(50, 30, 60)
    for k in (0, 20):
        cv2.circle(image, tuple(np.round(hand.keypoints[k]).astype(int)), 2, (255, 255, 255) if k else (0, 0, 255), -1)
    canvas = np.zeros((300, 400, 3), np.uint8)
    pasted = paste_hand(canvas, image, hand, 1.5, (60.0, 40.0), flip, angle)
    for k, channel in ((0, 2), (20, 0)):
        lit = canvas[..., channel] > 128 if k else (canvas[..., 2] > 128) & (canvas[..., 0] < 64)
        blob = np.argwhere(lit)
        np.testing.assert_allclose(blob.mean(axis=0)[::-1], pasted.keypoints[k], atol=1.0)
    np.testing.assert_allclose(pasted.box, keypoint_box(pasted.keypoints, pasted.visible), atol=1e-3)
    assert pasted.handedness == ("right" if flip else "left")


@pytest.mark.parametrize("scale, offset, flip", [(0.4, (200.0, 30.0), False), (1.7, (-60.0, 10.0), True),
                                               (1.0, (-100.0, -40.0), False)])
def test_pasting_only_the_hands_window_blends_what_a_whole_image_paste_does(scale, offset, flip):
    rng = np.random.default_rng(4)
    image = rng.integers(0, 255, (150, 200, 3), dtype=np.uint8)
    hand = square_hand(4, 80, 66)  # near the image's left and bottom edges
    background = rng.integers(0, 255, (240, 320, 3), dtype=np.uint8)
    sign = -1.0 if flip else 1.0
    centre = (hand.box[0] + hand.box[2]) / 2.0
    matrix = np.array([[sign * scale, 0.0, (2.0 * centre * scale if flip else 0.0) + offset[0]], [0.0, scale, offset[1]]])
    flags = cv2.INTER_AREA if scale < 1.0 else cv2.INTER_LINEAR
    warped = cv2.warpAffine(image, matrix, (320, 240), flags=flags, borderMode=cv2.BORDER_CONSTANT).astype(np.float32)
    alpha = cv2.warpAffine(hand_mask(hand.keypoints, hand.box, (150, 200)), matrix, (320, 240),
                           flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)[..., None]
    expected = (background.astype(np.float32) * (1.0 - alpha) + warped * alpha).round().astype(np.uint8)
    canvas = background.copy()
    paste_hand(canvas, image, hand, scale, offset, flip)
    assert np.abs(canvas.astype(int) - expected.astype(int)).max() <= 1


def test_paste_spec_makes_deterministic_frames_of_real_hands(tmp_path):
    labels, backgrounds = tmp_path / "labels", tmp_path / "bg"
    labels.mkdir(), backgrounds.mkdir()
    rng = np.random.default_rng(0)
    image = rng.integers(0, 255, (100, 120, 3), dtype=np.uint8)
    cv2.imwrite(str(labels / "a.png"), image)
    write_labels(labels, [(Sample(image, [square_hand(20, 20, 50)]), "a.png")], {})
    for i in range(12):
        cv2.imwrite(str(backgrounds / f"{i}.jpg"), rng.integers(0, 255, (90, 120, 3), dtype=np.uint8))
    dataset = open_dataset(f"paste:{labels}:{backgrounds}:5:3")
    first, again = dataset[2], open_dataset(f"paste:{labels}:{backgrounds}:5:3")[2]
    assert len(dataset) == 5 and first.image.shape == (480, 640, 3) and 1 <= len(first.hands) <= 3
    np.testing.assert_array_equal(first.image, again.image)
    for hand in first.hands:
        assert 0 <= hand.box[0] < hand.box[2] <= 640 and 0 <= hand.box[1] < hand.box[3] <= 480
    turned = open_dataset(f"paste:{labels}:{backgrounds}:5:3:1")
    np.testing.assert_array_equal(turned[2].image, open_dataset(f"paste:{labels}:{backgrounds}:5:3:1")[2].image)
    assert not np.array_equal(turned[2].image, first.image)
    for bad in ("2", "often"):
        with pytest.raises(ValueError, match="ROTATE must be a probability"):
            open_dataset(f"paste:{labels}:{backgrounds}:5:3:{bad}")
    with pytest.raises(ValueError, match="no labelled hand"):
        empty = tmp_path / "empty"
        empty.mkdir()
        write_labels(empty, [], {})
        open_dataset(f"paste:{empty}:{backgrounds}")


def test_paste_scenes_keeps_the_scenes_hands_and_pastes_beside_them(tmp_path):
    labels, backgrounds = tmp_path / "labels", tmp_path / "bg"
    labels.mkdir(), backgrounds.mkdir()
    rng = np.random.default_rng(1)
    scene = rng.integers(0, 255, (240, 320, 3), dtype=np.uint8)
    scene[100:140, 60:100] = 255
    close_up = rng.integers(0, 255, (240, 320, 3), dtype=np.uint8)
    cv2.imwrite(str(labels / "scene.png"), scene)
    cv2.imwrite(str(labels / "close.png"), close_up)
    write_labels(labels, [(Sample(scene, [square_hand(60, 100, 40)]), "scene.png"),
                          (Sample(close_up, [square_hand(20, 20, 200)]), "close.png")], {})
    for i in range(12):
        cv2.imwrite(str(backgrounds / f"{i}.jpg"), rng.integers(0, 255, (90, 120, 3), dtype=np.uint8))
    dataset = open_dataset(f"paste-scenes:{labels}:{backgrounds}:6:4")
    assert dataset.scenes == [0]
    frame = dataset[3]
    np.testing.assert_array_equal(frame.image, open_dataset(f"paste-scenes:{labels}:{backgrounds}:6:4")[3].image)
    assert frame.image.shape == (480, 640, 3) and 2 <= len(frame.hands) <= 3
    kept = frame.hands[0]
    # the 320x240 scene is fitted to 640x480 (x2) with no room left: its white 40 px square is 80 px.
    np.testing.assert_allclose(kept.box, [120.5, 200.5, 200.5, 280.5])
    assert frame.image[240, 160].min() == 255
    for pasted in frame.hands[1:]:
        side = max(pasted.box[2] - pasted.box[0], pasted.box[3] - pasted.box[1])
        assert 0.6 * 80 * 0.99 <= side <= 1.6 * 80 * 1.01
        centre = (pasted.box[:2] + pasted.box[2:]) / 2
        assert np.linalg.norm(centre - (kept.box[:2] + kept.box[2:]) / 2) <= 2.5 * 80 * 1.6 + 1
    with pytest.raises(ValueError, match="no scene to paste hands into"):
        only_close = tmp_path / "close"
        only_close.mkdir()
        cv2.imwrite(str(only_close / "close.png"), close_up)
        write_labels(only_close, [(Sample(close_up, [square_hand(20, 20, 200)]), "close.png")], {})
        open_dataset(f"paste-scenes:{only_close}:{backgrounds}")
