"""Building network inputs from Samples, with random augmentation.

Landmark network: each hand box is framed with runtime.crop_framing.region_from_box(box,
CROP_SCALE), jittered (scale, rotation, shift, maybe quarter turns), warped to a 256x256
crop with the same 2x3 matrix that moves the keypoints, optionally flipped (handedness
swapped), then colour-jittered and blurred.

Detector: the frame is letterboxed to 256x256 as the runtime does it (aspect kept,
centred, padded with 0; runtime/letterbox.py) or, for augmentation, a random square
window of the frame is mapped onto the input instead (zoom in / out), or a window sized
so that one hand fills 60-100% of it (close-ups), optionally flipped, turned by a
quarter, half or three-quarter turn (hands pointing down or sideways, cameras held
upside down), colour-jittered and put through camera effects (training/synth/degrade.py:
exposure and colour casts, low light, motion blur, noise, JPEG). Four such inputs tiled
2x2 make a mosaic (small hands, mixed backgrounds; mosaic_example). Hands cut by the window below ``min_visible`` of
their area, and hands the frame's own edges cut (training/sample.py is_cut), are not
background: they come out as ignore regions, whose anchors are neither positive nor negative.
Boxes come out normalised: n = (u + 0.5) / 256 for an input-pixel coordinate u in the
pixel-centre convention, so 0 and 1 are the outer edges of the 256x256 input.

All randomness comes from the ``numpy.random.Generator`` passed in; ``None`` means no
augmentation (the view the runtime produces). Images stay H x W x 3 uint8 BGR until
the last step, which returns RGB.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from models.conventions import BOX_MARGIN, INPUT_SIZE, NUM_KEYPOINTS
from runtime.crop_framing import (CROP_SCALE, CropRegion, apply_affine, frame_to_crop_matrix,
                             invert_affine, region_from_box)
from runtime.letterbox import Letterbox, Letterboxer
from runtime.tracking import turned_landmark_box
from training.train_config import CropAugment, FrameAugment
from training.sample import HandAnnotation, Sample, is_cut, whole_hands
from training.synth.degrade import DegradeConfig, degrade

CROP_SIZE = INPUT_SIZE
"""Side of the landmark network's input crop, pixels (256)."""
DETECTOR_SIZE = INPUT_SIZE
"""Side of the detector's letterboxed input, pixels (256)."""
SWAPPED_HANDEDNESS = {"left": "right", "right": "left", "unknown": "unknown"}
CAMERA_EFFECTS = DegradeConfig(exposure_probability=0.6, motion_blur_probability=0.3,
                               defocus_probability=0.15, noise_probability=0.5,
                               jpeg_probability=0.4, low_light_probability=0.25)
"""Camera effects of the augmentation (applied with probability ``camera`` of an input)."""


@dataclass
class LandmarkExample:
    """A landmark-network input and its labels.

    image: (256, 256, 3) uint8 RGB crop. keypoints: (21, 2) float32 crop pixels.
    visible: (21,) bool. handedness: of the hand as it appears in the crop.
    matrix: (2, 3) float64 frame -> crop affine matrix that made the crop.
    """

    image: np.ndarray
    keypoints: np.ndarray
    visible: np.ndarray
    handedness: str
    matrix: np.ndarray


@dataclass
class DetectorExample:
    """A detector input and its labels.

    image: (256, 256, 3) uint8 RGB letterboxed frame. boxes: (K, 4) float32 x1, y1, x2,
    y2 normalised to [0, 1] of the input (K may be 0). ignore: (M, 4) float32 regions of
    hands cut by the window, in the same units (M may be 0).
    """

    image: np.ndarray
    boxes: np.ndarray
    ignore: np.ndarray = field(default_factory=lambda: np.zeros((0, 4), np.float32))


def compose_affine(outer: np.ndarray, inner: np.ndarray) -> np.ndarray:
    """2x3 matrix applying ``inner`` first, then ``outer``."""
    full = np.vstack([outer, [0.0, 0.0, 1.0]]) @ np.vstack([inner, [0.0, 0.0, 1.0]])
    return full[:2]


def horizontal_flip_matrix(size: int) -> np.ndarray:
    """2x3 matrix mirroring a size x size image left-right (pixel-centre convention)."""
    return np.array([[-1.0, 0.0, size - 1.0], [0.0, 1.0, 0.0]])


def quarter_turn_matrix(size: int, turns: int) -> np.ndarray:
    """2x3 matrix of ``np.rot90(image, turns)`` on a size x size image (pixel-centre
    convention): each turn is a quarter turn counter-clockwise, (x, y) -> (y, size - 1 - x)."""
    turn = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, size - 1.0]])
    matrix = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    for _ in range(turns % 4):
        matrix = compose_affine(turn, matrix)
    return matrix


def quarter_turns(rng: np.random.Generator, probability: float) -> int:
    """With ``probability``, 1, 2 or 3 quarter turns (equally likely), else 0; no draw at
    all when probability is 0, so that random streams without turns stay as they were."""
    if probability > 0 and rng.random() < probability:
        return int(rng.integers(1, 4))
    return 0


def warp_antialiased(image: np.ndarray, matrix: np.ndarray, size: int) -> np.ndarray:
    """cv2.warpAffine of ``image`` (H x W x C uint8) to size x size, pad 0, bilinear.

    When the warp shrinks by more than 2x, the needed part of the image is first
    downscaled with INTER_AREA so that the result does not alias; the geometry is the
    same as a plain warpAffine with ``matrix``.
    """
    scale = float(np.sqrt(abs(np.linalg.det(matrix[:, :2]))))
    if scale < 0.5:
        corners = np.array([[-0.5, -0.5], [size - 0.5, -0.5], [-0.5, size - 0.5],
                            [size - 0.5, size - 0.5]])
        src = apply_affine(invert_affine(matrix), corners)
        h, w = image.shape[:2]
        x0, y0 = (max(int(np.floor(v)) - 1, 0) for v in src.min(axis=0))
        x1 = min(int(np.ceil(src[:, 0].max())) + 2, w)
        y1 = min(int(np.ceil(src[:, 1].max())) + 2, h)
        if x1 - x0 >= 2 and y1 - y0 >= 2:
            roi = image[y0:y1, x0:x1]
            small_w = max(int(round((x1 - x0) * scale)), 1)
            small_h = max(int(round((y1 - y0) * scale)), 1)
            rx, ry = small_w / (x1 - x0), small_h / (y1 - y0)
            # frame -> roi -> downscaled roi, in the pixel-centre convention.
            to_small = np.array([[rx, 0.0, (0.5 - x0) * rx - 0.5],
                                 [0.0, ry, (0.5 - y0) * ry - 0.5]])
            image = cv2.resize(roi, (small_w, small_h), interpolation=cv2.INTER_AREA)
            matrix = compose_affine(matrix, invert_affine(to_small))
    return cv2.warpAffine(image, matrix, (size, size), flags=cv2.INTER_LINEAR,
                          borderMode=cv2.BORDER_CONSTANT, borderValue=0)


def color_jitter(image: np.ndarray, rng: np.random.Generator, strength: float) -> np.ndarray:
    """Random brightness, contrast and saturation, each by a factor in 1 +- strength.

    Brightness b scales every value; contrast c moves it away from the image's mean m; saturation
    s moves each pixel away from its own grey g (channel mean): b * c * (s * x + (1 - s) * g) +
    b * m * (1 - c), one 3x3 colour matrix and offset applied in a single cv2.transform pass.
    image: H x W x 3 uint8 (any channel order). Returns the same shape and dtype.
    """
    if strength <= 0:
        return image
    brightness, contrast, saturation = 1.0 + rng.uniform(-strength, strength, size=3)
    mean = float(np.mean(cv2.mean(image)[:3]))
    gain = brightness * contrast
    matrix = np.full((3, 4), gain * (1.0 - saturation) / 3.0)
    matrix[:, :3] += np.eye(3) * gain * saturation
    matrix[:, 3] = brightness * mean * (1.0 - contrast)
    return cv2.transform(np.ascontiguousarray(image), matrix)


def random_blur(image: np.ndarray, rng: np.random.Generator, prob: float) -> np.ndarray:
    """With probability ``prob``, a Gaussian blur of sigma in [0.3, 1.5] pixels.

    image: H x W x 3 uint8 (any channel order). Returns the same shape and dtype.
    """
    if rng.random() >= prob:
        return image
    return cv2.GaussianBlur(image, (0, 0), sigmaX=float(rng.uniform(0.3, 1.5)))


def camera_effects(image: np.ndarray, rng: np.random.Generator, prob: float) -> np.ndarray:
    """With probability ``prob``, CAMERA_EFFECTS on image (H x W x 3 uint8); same shape and dtype."""
    if rng.random() >= prob:
        return image
    return degrade(image, rng, CAMERA_EFFECTS)


def jittered_region(box: np.ndarray, rng: np.random.Generator | None,
                    aug: CropAugment, angle_deg: float = 0.0) -> CropRegion:
    """The crop region of a hand box (region_from_box with CROP_SCALE, turned by angle_deg),
    randomly jittered: scale, shift, an angle within +-aug.rotation, and with probability
    aug.quarter_turn one to three quarter turns more."""
    region = region_from_box(box, CROP_SCALE, angle_deg)
    if rng is None:
        return region
    side = region.side * float(np.exp(rng.uniform(-np.log1p(aug.scale), np.log1p(aug.scale))))
    dx, dy = rng.uniform(-aug.shift, aug.shift, size=2) * region.side
    angle = region.angle_deg + float(rng.uniform(-aug.rotation, aug.rotation))
    angle += 90.0 * quarter_turns(rng, aug.quarter_turn)
    return CropRegion(region.cx + float(dx), region.cy + float(dy), side, angle)


def warped_crop(image: np.ndarray, box: np.ndarray, rng: np.random.Generator | None,
                aug: CropAugment, angle_deg: float = 0.0) -> tuple[np.ndarray, np.ndarray, bool]:
    """The landmark crop of box (4,) turned by angle_deg in ``image`` (H x W x 3 uint8 BGR):
    the jittered crop region, maybe flipped, warped with a plain bilinear warp as
    runtime/landmarks.py crop_hand does it, then colour, blur and camera effects. Returns
    ((256, 256, 3) uint8 RGB crop, (2, 3) float64 frame -> crop matrix, whether it was
    flipped). rng None: the runtime's crop."""
    matrix = frame_to_crop_matrix(jittered_region(box, rng, aug, angle_deg), CROP_SIZE)
    flipped = rng is not None and rng.random() < aug.flip
    if flipped:
        matrix = compose_affine(horizontal_flip_matrix(CROP_SIZE), matrix)
    crop = cv2.warpAffine(image, matrix, (CROP_SIZE, CROP_SIZE), flags=cv2.INTER_LINEAR,
                          borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    if rng is not None:
        crop = camera_effects(random_blur(color_jitter(crop, rng, aug.color), rng, aug.blur),
                              rng, aug.camera)
    return np.ascontiguousarray(crop[..., ::-1]), matrix, flipped


def landmark_example(image: np.ndarray, hand: HandAnnotation, rng: np.random.Generator | None,
                     aug: CropAugment = CropAugment()) -> LandmarkExample:
    """Crop one hand out of ``image`` (H x W x 3 uint8 BGR) for the landmark network.

    With rng None the crop is the runtime's (region_from_box, no jitter, no flip). With
    probability aug.upright it is turned like the runtime's rotated tracking crop
    (runtime/tracking.py turned_landmark_box of the visible keypoints) before the jitter.
    """
    box, angle = hand.box, 0.0
    if rng is not None and aug.upright > 0 and rng.random() < aug.upright:
        height, width = image.shape[:2]
        turned = turned_landmark_box(np.column_stack([hand.keypoints, hand.visible]), BOX_MARGIN, (width, height))
        if turned is not None:
            box, angle = turned.box, turned.angle_deg
    crop, matrix, flipped = warped_crop(image, box, rng, aug, angle)
    handedness = SWAPPED_HANDEDNESS[hand.handedness] if flipped else hand.handedness
    keypoints = apply_affine(matrix, hand.keypoints).astype(np.float32)
    return LandmarkExample(crop, keypoints, hand.visible.copy(), handedness, matrix)


def handless_example(image: np.ndarray, box: np.ndarray, rng: np.random.Generator | None,
                     aug: CropAugment = CropAugment()) -> LandmarkExample:
    """The crop of a box (4,) that shows no hand (training/negative_crops.py), augmented like
    a hand's: every keypoint at 0 and not visible, handedness "unknown"."""
    crop, matrix, _ = warped_crop(image, box, rng, aug)
    return LandmarkExample(crop, np.zeros((NUM_KEYPOINTS, 2), np.float32), np.zeros(NUM_KEYPOINTS, bool),
                           "unknown", matrix)


def letterbox_matrix(box: Letterbox) -> np.ndarray:
    """2x3 frame -> input matrix of the runtime's plain letterbox (runtime/letterbox.py)."""
    sx, sy = box.scale_x, box.scale_y
    return np.array([[sx, 0.0, 0.5 * sx - 0.5 + box.pad_x],
                     [0.0, sy, 0.5 * sy - 0.5 + box.pad_y]])


def window_matrix(window: tuple[float, float, float], size: int) -> np.ndarray:
    """2x3 matrix (pixel-centre convention) mapping a square window onto size x size.

    window: centre x, centre y and side in pixel-edge coordinates (pixel j spans
    [j, j + 1], i.e. edge = centre-convention coordinate + 0.5).
    """
    cx, cy, side = window
    s = size / side
    # edge coordinates e = x + 0.5: e_out = s * (e_in - window corner).
    return np.array([[s, 0.0, s * (0.5 - (cx - side / 2)) - 0.5],
                     [0.0, s, s * (0.5 - (cy - side / 2)) - 0.5]])


def random_window(width: int, height: int, hands: list[HandAnnotation],
                  rng: np.random.Generator, aug: FrameAugment) -> tuple[float, float, float]:
    """A random square window (edge coordinates, see window_matrix): side a random
    fraction of the larger frame side; when the frame has hands, one of them has its
    centre inside."""
    side = max(width, height) * float(np.exp(rng.uniform(np.log(aug.crop_min), np.log(aug.crop_max))))
    hand = hands[int(rng.integers(len(hands)))] if hands else None
    centre = []
    for extent, axis in ((width, 0), (height, 1)):
        low, high = sorted((side / 2.0, extent - side / 2.0))
        if hand is not None:
            hand_centre = (hand.box[axis] + hand.box[axis + 2]) / 2.0 + 0.5
            low, high = max(low, hand_centre - side / 2.0), min(high, hand_centre + side / 2.0)
            if low > high:
                low = high = hand_centre
        centre.append(float(rng.uniform(low, high)))
    return centre[0], centre[1], side


def zoom_window(hands: list[HandAnnotation], rng: np.random.Generator,
                aug: FrameAugment) -> tuple[float, float, float]:
    """A square window (edge coordinates, see window_matrix) in which one random hand's
    box, its longer side, fills a fraction in [aug.zoom_fill_min, aug.zoom_fill_max] of the side; the hand's
    centre lies within the middle third, so it may be cut by the window edge."""
    hand = hands[int(rng.integers(len(hands)))]
    x1, y1, x2, y2 = (float(v) for v in hand.box)
    side = max(x2 - x1, y2 - y1, 2.0) / float(rng.uniform(aug.zoom_fill_min, aug.zoom_fill_max))
    cx, cy = (x1 + x2) / 2.0 + 0.5, (y1 + y2) / 2.0 + 0.5
    dx, dy = rng.uniform(-side / 6.0, side / 6.0, size=2)
    return cx + float(dx), cy + float(dy), side


def split_boxes(boxes: np.ndarray, matrix: np.ndarray, size: int,
                min_visible: float) -> tuple[np.ndarray, np.ndarray]:
    """Boxes (K, 4) frame pixels -> (kept (M, 4), cut (C, 4)) normalised boxes of the
    size x size input, clipped to it.

    matrix: 2x3 frame -> input matrix that keeps boxes axis-aligned: scales, shifts, flips
    and quarter turns (the image of one corner pair is again a corner pair).
    Kept boxes keep at least ``min_visible`` of their area; cut boxes keep less but are
    still at least one input pixel wide and high (they become ignore regions); the rest
    lie outside the input. Both float32.
    """
    empty = np.zeros((0, 4), np.float32)
    if len(boxes) == 0:
        return empty, empty
    corners = apply_affine(matrix, boxes.reshape(-1, 2)).reshape(-1, 4) + 0.5
    x1 = np.minimum(corners[:, 0], corners[:, 2])
    x2 = np.maximum(corners[:, 0], corners[:, 2])
    y1 = np.minimum(corners[:, 1], corners[:, 3])
    y2 = np.maximum(corners[:, 1], corners[:, 3])
    area = (x2 - x1) * (y2 - y1)
    cx1, cy1 = np.clip(x1, 0, size), np.clip(y1, 0, size)
    cx2, cy2 = np.clip(x2, 0, size), np.clip(y2, 0, size)
    kept_area = (cx2 - cx1) * (cy2 - cy1)
    inside = (cx2 - cx1 >= 1) & (cy2 - cy1 >= 1)
    keep = (kept_area >= min_visible * np.maximum(area, 1e-9)) & inside
    clipped = (np.stack([cx1, cy1, cx2, cy2], axis=1) / size).astype(np.float32)
    return clipped[keep], clipped[inside & ~keep]


def transform_boxes(boxes: np.ndarray, matrix: np.ndarray, size: int,
                    min_visible: float) -> np.ndarray:
    """The kept boxes of split_boxes: (K, 4) frame pixels -> (M, 4) float32 normalised."""
    return split_boxes(boxes, matrix, size, min_visible)[0]


def detector_example(sample: Sample, rng: np.random.Generator | None,
                     aug: FrameAugment = FrameAugment()) -> DetectorExample:
    """Letterbox a frame (H x W x 3 uint8 BGR) for the detector, with its hand boxes.

    With rng None (and with probability aug.plain_prob when augmenting) the frame is
    letterboxed exactly as the runtime does it (runtime.letterbox.Letterboxer);
    otherwise, with probability aug.zoom_prob when it has hands, a close-up window of one
    hand (zoom_window), else a random window (random_window); then maybe flipped, and
    with probability aug.quarter_turn turned by 1-3 quarter turns (equally likely).
    """
    height, width = sample.image.shape[:2]
    if rng is None or rng.random() < aug.plain_prob:
        canvas, box = Letterboxer(DETECTOR_SIZE, DETECTOR_SIZE, pad_value=0)(sample.image)
        image, matrix = canvas.copy(), letterbox_matrix(box)
    else:
        whole = whole_hands(sample)
        if whole and rng.random() < aug.zoom_prob:
            window = zoom_window(whole, rng, aug)
        else:
            window = random_window(width, height, sample.hands, rng, aug)
        matrix = window_matrix(window, DETECTOR_SIZE)
        image = warp_antialiased(sample.image, matrix, DETECTOR_SIZE)
    if rng is not None and rng.random() < aug.flip:
        image = image[:, ::-1]
        matrix = compose_affine(horizontal_flip_matrix(DETECTOR_SIZE), matrix)
    turns = quarter_turns(rng, aug.quarter_turn) if rng is not None else 0
    if turns:
        image = np.rot90(image, turns)
        matrix = compose_affine(quarter_turn_matrix(DETECTOR_SIZE, turns), matrix)
    if rng is not None:
        image = random_blur(color_jitter(image, rng, aug.color), rng, aug.blur)
        image = camera_effects(np.ascontiguousarray(image), rng, aug.camera)
    boxes = np.array([hand.box for hand in sample.hands], np.float64).reshape(-1, 4)
    cut_hand = np.array([is_cut(hand, width, height) for hand in sample.hands], bool)
    min_visible = aug.min_visible if rng is not None else 0.0
    kept, cut = split_boxes(boxes[~cut_hand], matrix, DETECTOR_SIZE, min_visible)
    _, cut_by_frame = split_boxes(boxes[cut_hand], matrix, DETECTOR_SIZE, np.inf)
    return DetectorExample(np.ascontiguousarray(image[..., ::-1]), kept, np.concatenate([cut, cut_by_frame]))


def mosaic_example(tiles: list[DetectorExample]) -> DetectorExample:
    """Four detector inputs (each 256x256) shrunk to half size and tiled 2x2, in the
    order top-left, top-right, bottom-left, bottom-right; their boxes and ignore
    regions move with them. Returns one DetectorExample of the same size."""
    if len(tiles) != 4:
        raise ValueError(f"a mosaic needs 4 tiles, got {len(tiles)}")
    half = DETECTOR_SIZE // 2
    image = np.zeros((DETECTOR_SIZE, DETECTOR_SIZE, 3), np.uint8)
    boxes, ignore = [], []
    for k, tile in enumerate(tiles):
        row, col = divmod(k, 2)
        image[row * half:(row + 1) * half, col * half:(col + 1) * half] = cv2.resize(
            tile.image, (half, half), interpolation=cv2.INTER_AREA)
        offset = np.array([col, row, col, row], np.float32) * 0.5
        boxes.append(tile.boxes * 0.5 + offset)
        ignore.append(tile.ignore * 0.5 + offset)
    return DetectorExample(image, np.concatenate(boxes).astype(np.float32),
                           np.concatenate(ignore).astype(np.float32))
