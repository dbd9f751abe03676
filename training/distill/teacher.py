"""A peer model set (runtime/peer/: the official MediaPipe models by default) as a teacher.

Stills: the palm detector finds palms; each palm's rotated region gives landmarks
(pass 1); the region of pass 1's landmarks gives them again (pass 2, as tracking would on
the next frame). Pass 2 is the label; how far it moved from pass 1 (``drift``) says how
sure the teacher is. A still the teacher is not sure of gets a second look inside a black
border (``label_still``): MediaPipe's palm detector misses or doubts hands that fill the
frame. Videos: the peer pipeline in tracking mode over every frame, so the
labels of one hand form a track whose smoothness can be judged (confidence.py).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass

import cv2
import numpy as np

from runtime.landmark_filter import hand_size
from runtime.boxes import overlaps_any
from runtime.errors import InputError
from runtime.peer.model_sets import DEFAULT_PEER, PEER_MODELS_DIR, PEER_NAMES, model_set, peer_model_paths
from runtime.peer.pipeline import PeerPipeline, landmark_box
from runtime.peer.roi import SAME_HAND_IOU, HandRegion, region_from_landmarks, region_from_palm
from runtime.results import Handedness

TEACHERS = PEER_NAMES
RETRY_BORDER = 0.4
"""Black border, as a share of the still's longer side, of the teacher's second look at a still
it was not sure of. On the digit photos (100x100, the hand filling the frame) of the
validation students (407 photos; training/gestures/label_sets.py is_validation), one look
finds 362 hands, and a second look inside a border of 0.15 / 0.25 / 0.4 finds 404 / 402 /
405, of which the digit classifier names 402 / 400 / 404 right: 0.4 was kept. A border on
every still instead of a second look loses hands on photos whose hands are small (0.25: of
120 SubhiH photos 125 -> 109 confident hands, of 120 msebastien photos 114 -> 53)."""


@dataclass
class TeacherHand:
    """One hand as the teacher sees it.

    keypoints: (21, 2) float32 frame pixels; presence: hand presence in [0, 1];
    palm_score: palm detector score (None for tracked video frames); drift: mean distance
    between the two landmark passes over the hand size (None for video frames);
    track_id: the hand's track in a video (0 for stills); handedness: the landmark
    model's Handedness (runtime/results.py), None when it gives none.
    """

    keypoints: np.ndarray
    presence: float
    palm_score: float | None = None
    drift: float | None = None
    track_id: int = 0
    handedness: Handedness | None = None


def with_border(frame: np.ndarray, share: float) -> tuple[np.ndarray, int]:
    """(frame HxWx3 inside a black border of round(share x its longer side) pixels, that
    border in pixels); the frame itself and 0 when that rounds to no pixel (share <= 0)."""
    border = round(max(share, 0.0) * max(frame.shape[:2]))
    if border == 0:
        return frame, 0
    return cv2.copyMakeBorder(frame, border, border, border, border, cv2.BORDER_CONSTANT, value=(0, 0, 0)), border


def best_hand(hands: list[TeacherHand]) -> TeacherHand | None:
    """The hand of highest presence, None when there are none."""
    return max(hands, key=lambda hand: hand.presence, default=None)


def best_presence(hands: list[TeacherHand]) -> float:
    """The highest presence among hands, 0 when there are none."""
    best = best_hand(hands)
    return best.presence if best is not None else 0.0


def _remove_duplicates(hands: list[TeacherHand]) -> list[TeacherHand]:
    """Hands with overlapping landmark boxes merged into the one with the higher presence."""
    kept: list[TeacherHand] = []
    kept_boxes: list[np.ndarray] = []
    for hand in sorted(hands, key=lambda h: -h.presence):
        box = landmark_box(hand.keypoints)
        if not overlaps_any(box, kept_boxes, SAME_HAND_IOU):
            kept.append(hand)
            kept_boxes.append(box)
    return kept


class PeerTeacher:
    """Labels BGR frames with one peer model set (model) in models_dir (`python -m tools.fetch_peer_models`).

    palm_threshold: least palm score for a palm to be looked at (low, so that unsure
    hands are seen and the whole image can be rejected); max_hands: most hands per frame.
    Stills and videos share the sessions of one PeerPipeline (its palm detector and
    landmark stage for stills, the pipeline itself in tracking mode for videos).
    Raises runtime.errors.ModelFileError naming the fetch command when the files are missing.
    """

    def __init__(self, models_dir=PEER_MODELS_DIR, model: str = DEFAULT_PEER, provider: str = "cpu",
                 max_hands: int = 2, palm_threshold: float = 0.3) -> None:
        self.name = model_set(model).label
        self.paths = peer_model_paths(models_dir, model)
        self.pipeline = PeerPipeline(models_dir, model=model, provider=provider, max_hands=max_hands,
                                    detection_threshold=palm_threshold, tracking=True)
        self.palms = self.pipeline.detector

    def _landmarks(self, frame: np.ndarray, region: HandRegion) -> tuple[np.ndarray, float, Handedness]:
        found = self.pipeline.region_landmarks(frame, region)
        return found.landmarks[:, :2], found.confidence, found.handedness

    def label_image(self, frame: np.ndarray, border: float = 0.0) -> list[TeacherHand]:
        """Hands in one HxWx3 uint8 BGR still (two passes per palm, duplicates merged). With
        border > 0 the teacher looks at the still inside a black border of that share of its
        longer side; keypoints are in the still's pixels either way."""
        frame, offset = with_border(frame, border)
        hands = []
        for palm in self.palms.detect(frame):
            first, presence_1, _ = self._landmarks(frame, region_from_palm(palm.box, palm.keypoints))
            second, presence_2, handedness = self._landmarks(frame, region_from_landmarks(first))
            drift = float(np.linalg.norm(second - first, axis=1).mean()) / hand_size(second)
            hands.append(TeacherHand((second - offset).astype(np.float32), min(presence_1, presence_2), palm.score,
                                     drift, handedness=handedness))
        return _remove_duplicates(hands)

    def label_still(self, frame: np.ndarray, sure: Callable[[list[TeacherHand]], bool],
                    border: float = RETRY_BORDER) -> tuple[list[TeacherHand], bool]:
        """(hands, whether they come from the second look) of one HxWx3 uint8 BGR still.

        The first look is label_image(frame); when sure(hands) is False and border > 0, a
        second look inside a border (label_image(frame, border)) replaces it if sure of its
        hands or if its best hand's presence is higher."""
        hands = self.label_image(frame)
        if border <= 0 or sure(hands):
            return hands, False
        second = self.label_image(frame, border)
        if sure(second) or best_presence(second) > best_presence(hands):
            return second, True
        return hands, False

    def track_video(self, frames: Iterable[np.ndarray]) -> Iterator[tuple[np.ndarray, list[TeacherHand]]]:
        """(frame, its tracked hands) for each BGR frame of one video, in order (peer tracking mode)."""
        self.pipeline.reset()
        for frame in frames:
            yield frame, [TeacherHand(h.landmarks[:, :2].copy(), float(h.score), track_id=h.track_id,
                                      handedness=h.handedness)
                          for h in self.pipeline.process(frame).hands]


def open_teacher(name: str, models_dir=PEER_MODELS_DIR, provider: str = "cpu", max_hands: int = 2) -> PeerTeacher:
    """The teacher called name (one of TEACHERS); ValueError for another name."""
    if name not in TEACHERS:
        raise InputError(f"unknown teacher {name!r}; choose one of {', '.join(TEACHERS)}")
    return PeerTeacher(models_dir, name, provider, max_hands)
