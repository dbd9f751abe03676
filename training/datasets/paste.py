"""Copy-paste: real, teacher-labelled hands cut out and pasted onto real backgrounds.

``paste:LABELS_DIR:BG_DIR[:N[:SEED[:ROTATE]]]`` yields N frames (640x480) of the ``train`` split of
BG_DIR's photos (training/datasets/backgrounds.py) with 1-3 hands taken from LABELS_DIR
(labels.json, e.g. ``data/distilled/train``). Each hand is cut along the convex hull of
its 21 keypoints, dilated by HULL_MARGIN of the hand's size and feathered, then scaled so
that its box's longer side is log-uniform between MIN_HAND_PX and MAX_HAND_FRACTION of
the frame's shorter side, maybe turned (with probability ROTATE, default 0, by an angle
uniform in +-180 degrees: hands pointing down and sideways), maybe mirrored, and put at a
random place (hands do not overlap). Real hands at every scale on real rooms, fabrics and faces: what the detector
needs and neither the synthetic engine nor the labelled photos give. Sample i is made
with a generator seeded by (SEED, i).

``paste-scenes:LABELS_DIR:BG_DIR[:N[:SEED[:ROTATE]]]`` pastes the same hands onto LABELS_DIR's own
photos of people instead (ScenePasteDataset): photos whose hands are small in them (people in
rooms, signers), fitted whole into the frame on a BG_DIR photo and keeping their hands as
labels, with 1-2 more hands pasted beside those hands, at their size: beside and in front of
faces and bodies, where a hand-free background photo never puts them.
"""

from __future__ import annotations

from collections.abc import Callable

import cv2
import numpy as np

from runtime.boxes import box_iou
from runtime.crop_framing import apply_affine
from training.datasets.backgrounds import background_files
from training.augment import compose_affine
from training.datasets.base import HandDataset, keypoint_box, read_image
from training.datasets.labels import LabelsDataset
from training.labels_json import LabelRecord
from training.sample import HandAnnotation, Sample, is_cut
from training.synth.backgrounds import image_crop

FRAME_SIZE = (640, 480)
HULL_MARGIN = 0.08
"""The cut-out reaches this fraction of the hand's size beyond the keypoints' hull."""
FEATHER = 0.025
"""Sigma of the mask's soft edge, fraction of the hand's size."""
MIN_HAND_PX = 16.0
MAX_HAND_FRACTION = 0.9
MAX_HANDS = 3
MAX_OVERLAP = 0.05
"""A pasted hand's box may share at most this much IoU with one already pasted."""
SWAPPED = {"left": "right", "right": "left", "unknown": "unknown"}
SCENE_MIN_SIDE = 200
"""paste-scenes: photos whose shorter side is at least this many pixels..."""
SCENE_MAX_HAND = 0.35
"""...and whose every hand's box side is at most this fraction of that side are the scenes."""
SCENE_HANDS = 2
"""paste-scenes pastes 1 to this many hands into a scene."""
SCENE_SIZE_RATIO = (0.6, 1.6)
"""A hand pasted into a scene is this many times (log-uniform) the side of the scene's hand it goes beside."""
SCENE_DISTANCE = (0.8, 2.5)
"""Its centre lies this many times that side (uniform) from that hand's centre, in any direction."""


def box_side(box) -> float:
    """The longer side of a hand box (4,) x1, y1, x2, y2 in pixels, at least 2."""
    return float(max(box[2] - box[0], box[3] - box[1], 2.0))


def hand_mask(keypoints: np.ndarray, box: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Soft mask (H, W) float32 in [0, 1] of one hand: the keypoints' convex hull dilated
    by HULL_MARGIN and feathered by FEATHER of the box's longer side. keypoints (21, 2)
    and box (4,) in pixels of an image of ``shape`` (H, W)."""
    size = box_side(box)
    mask = np.zeros(shape, np.uint8)
    hull = cv2.convexHull(np.round(keypoints).astype(np.int32).reshape(-1, 1, 2))
    cv2.fillConvexPoly(mask, hull, 255)
    radius = max(1, int(round(HULL_MARGIN * size)))
    mask = cv2.dilate(mask, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1)))
    soft = cv2.GaussianBlur(mask.astype(np.float32) / 255.0, (0, 0), max(0.5, FEATHER * size))
    return np.clip(soft, 0.0, 1.0)


def source_window(box: np.ndarray, shape: tuple[int, int]) -> tuple[int, int, int, int]:
    """The pixel rectangle (x0, y0, x1, y1) of an image of ``shape`` (H, W) that holds all of
    a hand's soft mask (hand_mask) and the pixels a warp of it reads: the box grown by the
    hull margin, four feather sigmas (the Gaussian kernel's reach) and two pixels."""
    size = box_side(box)
    reach = HULL_MARGIN * size + 4.0 * max(0.5, FEATHER * size) + 2.0
    h, w = shape
    x0, y0 = max(int(np.floor(box[0] - reach)), 0), max(int(np.floor(box[1] - reach)), 0)
    x1, y1 = min(int(np.ceil(box[2] + reach)) + 1, w), min(int(np.ceil(box[3] + reach)) + 1, h)
    return x0, y0, x1, y1


def rotation_about(centre: np.ndarray, angle_deg: float) -> np.ndarray:
    """2x3 matrix turning points by angle_deg (counter-clockwise on screen) about centre (2,)."""
    return cv2.getRotationMatrix2D((float(centre[0]), float(centre[1])), float(angle_deg), 1.0)


def turned_box(hand: HandAnnotation, angle_deg: float) -> np.ndarray:
    """The hand's box after turning it by angle_deg about its box centre: the box itself when
    the angle is 0, else the labels' box convention (datasets/base.py keypoint_box) around the
    turned keypoints. Returns (4,) float64 x1, y1, x2, y2 in the hand's image pixels."""
    box = np.asarray(hand.box, np.float64)
    if angle_deg == 0.0:
        return box
    turned = apply_affine(rotation_about((box[:2] + box[2:]) / 2.0, angle_deg), hand.keypoints)
    return keypoint_box(turned, hand.visible).astype(np.float64)


def paste_hand(canvas: np.ndarray, image: np.ndarray, hand: HandAnnotation, scale: float,
               offset: tuple[float, float], flip: bool, angle_deg: float = 0.0) -> HandAnnotation:
    """Paste one hand of ``image`` (H, W, 3 uint8 BGR) into ``canvas`` (h, w, 3 uint8 BGR,
    changed in place): turned by angle_deg about its box centre, mirrored about the turned
    box's centre when ``flip``, then image pixel p goes to scale * p + offset. Returns the
    hand's annotation in canvas pixels (keypoints, visibility, box: scale * turned_box +
    offset, handedness swapped when mirrored). Only the hand's window of the image
    (source_window) is masked, warped and blended."""
    box = np.asarray(hand.box, np.float64)
    turned = turned_box(hand, angle_deg)
    mirror_x = (turned[0] + turned[2]) / 2.0
    # pixel-centre convention: turn, mirror x -> 2m - x, then x' = scale * x + offset.
    mirror = np.array([[-1.0, 0.0, 2.0 * mirror_x], [0.0, 1.0, 0.0]]) if flip else np.eye(2, 3)
    placed = np.array([[scale, 0.0, offset[0]], [0.0, scale, offset[1]]])
    matrix = compose_affine(placed, compose_affine(mirror, rotation_about((box[:2] + box[2:]) / 2.0, angle_deg)))
    keypoints = apply_affine(matrix, hand.keypoints)
    annotation = HandAnnotation(keypoints, hand.visible, turned * scale + np.tile(offset, 2),
                                SWAPPED[hand.handedness] if flip else hand.handedness)
    sx0, sy0, sx1, sy1 = source_window(hand.box, image.shape[:2])
    window = apply_affine(matrix, [[sx0 - 0.5, sy0 - 0.5], [sx1 - 0.5, sy0 - 0.5],
                                   [sx0 - 0.5, sy1 - 0.5], [sx1 - 0.5, sy1 - 0.5]])
    h, w = canvas.shape[:2]
    dx0, dy0 = max(int(np.floor(window[:, 0].min())), 0), max(int(np.floor(window[:, 1].min())), 0)
    dx1, dy1 = min(int(np.ceil(window[:, 0].max())) + 1, w), min(int(np.ceil(window[:, 1].max())) + 1, h)
    if sx1 <= sx0 or sy1 <= sy0 or dx1 <= dx0 or dy1 <= dy0:
        return annotation
    origin = np.array([sx0, sy0], np.float64)
    mask = hand_mask(hand.keypoints - origin, np.asarray(hand.box, np.float64) - np.tile(origin, 2), (sy1 - sy0, sx1 - sx0))
    # window pixel q is image pixel q + origin; canvas window pixel r is canvas pixel r + (dx0, dy0).
    local = matrix.copy()
    local[:, 2] += matrix[:, :2] @ origin - np.array([dx0, dy0], np.float64)
    size = (dx1 - dx0, dy1 - dy0)
    flags = cv2.INTER_AREA if scale < 1.0 else cv2.INTER_LINEAR
    warped = cv2.warpAffine(image[sy0:sy1, sx0:sx1], local, size, flags=flags, borderMode=cv2.BORDER_CONSTANT)
    alpha = cv2.warpAffine(mask, local, size, flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)[..., None]
    region = canvas[dy0:dy1, dx0:dx1]
    region[:] = (region.astype(np.float32) * (1.0 - alpha) + warped.astype(np.float32) * alpha).round().astype(np.uint8)
    return annotation


class PasteDataset(HandDataset):
    """``count`` frames of real hands from ``labels`` pasted onto photos of ``backgrounds``;
    each hand is turned by an angle uniform in +-180 degrees with probability ``rotate``."""

    def __init__(self, labels, backgrounds, count: int, seed: int = 0, rotate: float = 0.0) -> None:
        if not 0.0 <= rotate <= 1.0:
            raise ValueError(f"ROTATE must be a probability in [0, 1], got {rotate}")
        self.hands = LabelsDataset(labels)
        self.pairs = [(i, k) for i, record in enumerate(self.hands.records) for k, hand in enumerate(record.hands)
                      if not record_cuts(record, hand)]
        if not self.pairs:
            raise ValueError(f"{labels} holds no labelled hand to paste (cut hands are not pasted)")
        self.background_files = background_files(backgrounds, "train")
        self.count, self.seed, self.rotate = int(count), int(seed), float(rotate)
        self.name = f"paste:{labels}:{backgrounds}:{count}:{seed}" + (f":{rotate:g}" if rotate else "")

    def __len__(self) -> int:
        return self.count

    def load(self, index: int) -> Sample:
        rng = np.random.default_rng([self.seed, index])
        width, height = FRAME_SIZE
        canvas = image_crop(rng, height, width, self.background_files)
        pasted: list[HandAnnotation] = []
        for _ in range(int(rng.integers(1, MAX_HANDS + 1))):
            hand = self.paste_one(rng, canvas, pasted,
                                  lambda: float(np.exp(rng.uniform(np.log(MIN_HAND_PX), np.log(MAX_HAND_FRACTION * min(width, height))))),
                                  lambda w, h: (rng.uniform(0, max(width - w, 1.0)), rng.uniform(0, max(height - h, 1.0))))
            if hand is not None:
                pasted.append(hand)
        return Sample(canvas, pasted, f"{self.name}/{index}")

    def paste_one(self, rng: np.random.Generator, canvas: np.ndarray, others: list[HandAnnotation],
                  side: Callable[[], float], place: Callable[[float, float], tuple[float, float]]) -> HandAnnotation | None:
        """Paste a random hand of the labels into canvas (H, W, 3 uint8, in place): its box's
        longer side side() pixels, maybe turned (rotate) and mirrored, the top-left corner of
        its turned box at place(width, height of that box). Returns its annotation in canvas
        pixels, or None (nothing pasted) where its box would overlap one of others' boxes by
        more than MAX_OVERLAP IoU."""
        record, k = self.pairs[int(rng.integers(len(self.pairs)))]
        source = self.hands.records[record]
        hand = source.hands[k]
        scale = side() / box_side(hand.box)
        angle = float(rng.uniform(-180.0, 180.0)) if self.rotate and rng.random() < self.rotate else 0.0
        turned = turned_box(hand, angle)
        w, h = (turned[2:] - turned[:2]) * scale
        x, y = place(w, h)
        offset = (x - turned[0] * scale, y - turned[1] * scale)
        planned = np.array([x, y, x + w, y + h])
        if others and box_iou(planned, np.stack([other.box for other in others])).max() > MAX_OVERLAP:
            return None
        return paste_hand(canvas, read_image(source.image_path), hand, scale, offset, bool(rng.random() < 0.5), angle)


def record_cuts(record: LabelRecord, hand: HandAnnotation) -> bool:
    """Whether the edges of the record's image cut the hand (training/sample.py is_cut);
    False when the image size is not stored."""
    return bool(record.width and record.height) and is_cut(hand, record.width, record.height)


def is_scene(record: LabelRecord) -> bool:
    """Whether a labelled photo is a scene for paste-scenes: its size is stored, its shorter
    side is at least SCENE_MIN_SIDE pixels, each of its hands' boxes at most SCENE_MAX_HAND
    of that side and none of them cut by its edges (a cut hand would look whole on the canvas)."""
    if not record.width or not record.height or not record.hands:
        return False
    shorter = min(record.width, record.height)
    return (shorter >= SCENE_MIN_SIDE and max(box_side(hand.box) for hand in record.hands) <= SCENE_MAX_HAND * shorter
            and not any(record_cuts(record, hand) for hand in record.hands))


def fitted_scene(rng: np.random.Generator, scene: Sample, canvas: np.ndarray) -> list[HandAnnotation]:
    """Put scene's whole image into canvas (H, W, 3 uint8 BGR, changed in place), scaled to
    fit it and at a random place, and return the scene's hands moved with it (canvas pixels)."""
    height, width = canvas.shape[:2]
    image_height, image_width = scene.image.shape[:2]
    scale = min(width / image_width, height / image_height)
    fitted_width, fitted_height = min(width, round(image_width * scale)), min(height, round(image_height * scale))
    resized = cv2.resize(scene.image, (fitted_width, fitted_height),
                         interpolation=cv2.INTER_AREA if scale < 1.0 else cv2.INTER_LINEAR)
    x0, y0 = int(rng.integers(0, width - fitted_width + 1)), int(rng.integers(0, height - fitted_height + 1))
    canvas[y0:y0 + fitted_height, x0:x0 + fitted_width] = resized
    # pixel-centre convention: x' = (x + 0.5) * fitted / original - 0.5 + x0.
    sx, sy = fitted_width / image_width, fitted_height / image_height
    shift = np.array([0.5 * sx - 0.5 + x0, 0.5 * sy - 0.5 + y0])
    factor = np.array([sx, sy])
    return [HandAnnotation(hand.keypoints * factor + shift, hand.visible, hand.box * np.tile(factor, 2) + np.tile(shift, 2),
                           hand.handedness, hand.keypoints_3d) for hand in scene.hands]


class ScenePasteDataset(PasteDataset):
    """``count`` frames of the scenes of ``labels`` (is_scene: people with small hands),
    each fitted on a photo of ``backgrounds`` with its hands kept, and 1 to SCENE_HANDS more
    hands of ``labels`` pasted beside a hand of the scene at about its size
    (SCENE_SIZE_RATIO, SCENE_DISTANCE); turned with probability ``rotate`` as PasteDataset."""

    def __init__(self, labels, backgrounds, count: int, seed: int = 0, rotate: float = 0.0) -> None:
        super().__init__(labels, backgrounds, count, seed, rotate)
        self.scenes = [i for i, record in enumerate(self.hands.records) if is_scene(record)]
        if not self.scenes:
            raise ValueError(f"{labels} holds no scene to paste hands into: a photo whose shorter side is at least "
                             f"{SCENE_MIN_SIDE} px and whose hands are at most {SCENE_MAX_HAND:g} of it, its size stored")
        self.name = "paste-scenes" + self.name[len("paste"):]

    def load(self, index: int) -> Sample:
        rng = np.random.default_rng([self.seed, index])
        width, height = FRAME_SIZE
        canvas = image_crop(rng, height, width, self.background_files)
        scene = self.hands.records[self.scenes[int(rng.integers(len(self.scenes)))]].load()
        hands = fitted_scene(rng, scene, canvas)
        anchors = list(hands)
        for _ in range(int(rng.integers(1, SCENE_HANDS + 1))):
            anchor = anchors[int(rng.integers(len(anchors)))]
            side = box_side(anchor.box)
            centre = (anchor.box[:2] + anchor.box[2:]) / 2.0
            turn = rng.uniform(0.0, 2.0 * np.pi)
            reach = rng.uniform(*SCENE_DISTANCE) * side

            def place(w: float, h: float) -> tuple[float, float]:
                x = centre[0] + reach * np.cos(turn) - w / 2.0
                y = centre[1] + reach * np.sin(turn) - h / 2.0
                return float(np.clip(x, 0.0, max(width - w, 0.0))), float(np.clip(y, 0.0, max(height - h, 0.0)))

            hand = self.paste_one(rng, canvas, hands,
                                  lambda: side * float(np.exp(rng.uniform(*np.log(SCENE_SIZE_RATIO)))), place)
            if hand is not None:
                hands.append(hand)
        return Sample(canvas, hands, f"{self.name}/{index}")
