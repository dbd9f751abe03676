"""Which teacher labels are kept: thresholds and the judgement of one image or video frame.

An image is kept only when the teacher found at least one hand and every hand it found
is confident: a hand the teacher saw but doubted would teach the detector that a hand is
background. Every rejection has a reason, counted in the dataset's info.json.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from training.distill.teacher import TeacherHand, hand_size
from training.sample import WHOLE_HAND_SHARE, inside_image, is_cut

NO_HAND = "no hand found"
LOW_PRESENCE = "low hand presence"
LOW_PALM_SCORE = "low palm score"
DRIFT = "landmarks moved between the two passes"
JITTER = "landmarks jump between video frames"
UNTRACKED = "hand not tracked in the neighbouring frames"
TOO_SMALL = "hand too small"
OUTSIDE = "hand mostly outside the image"
ONLY_CUT = "only hands the image's edges cut"


@dataclass
class ConfidenceConfig:
    """Thresholds of a confident label.

    min_presence: least hand presence; min_palm_score: least palm score (stills);
    max_drift: most mean landmark move between the two passes of a still, in hand sizes;
    max_jitter: most mean distance of a video frame's landmarks from the mean of the
    previous and next frames' (a second difference), in hand sizes; min_size: least
    hand size (larger side of the landmarks' box) in pixels; min_inside: least share of
    landmarks inside the image (below training/sample.py WHOLE_HAND_SHARE, images with
    cut hands are kept and training treats those hands as ignore regions).
    """

    min_presence: float = 0.9
    min_palm_score: float = 0.6
    max_drift: float = 0.04
    max_jitter: float = 0.04
    min_size: float = 32.0
    min_inside: float = WHOLE_HAND_SHARE


def hand_problem(hand: TeacherHand, width: int, height: int, config: ConfidenceConfig) -> str | None:
    """Why the hand's label is not confident (a reason constant), or None when it is.

    Checks presence, size and share inside the image always; palm score and drift when the
    teacher measured them (stills)."""
    if hand.presence < config.min_presence:
        return LOW_PRESENCE
    if hand.palm_score is not None and hand.palm_score < config.min_palm_score:
        return LOW_PALM_SCORE
    if hand.drift is not None and hand.drift > config.max_drift:
        return DRIFT
    if hand_size(hand.keypoints) < config.min_size:
        return TOO_SMALL
    if inside_image(hand.keypoints, width, height).mean() < config.min_inside:
        return OUTSIDE
    return None


def jitter(previous: np.ndarray, current: np.ndarray, following: np.ndarray) -> float:
    """Mean distance of current (21, 2) from the mean of its neighbours, over the hand size."""
    middle = (previous + following) / 2
    return float(np.linalg.norm(current - middle, axis=1).mean()) / hand_size(current)


def temporal_problem(hand: TeacherHand, previous: list[TeacherHand], following: list[TeacherHand],
                     config: ConfidenceConfig) -> str | None:
    """Why a video hand is not temporally consistent (UNTRACKED or JITTER), or None.

    previous / following: the hands of the neighbouring frames; the same hand is the one
    with the same track_id."""
    before = next((h for h in previous if h.track_id == hand.track_id), None)
    after = next((h for h in following if h.track_id == hand.track_id), None)
    if before is None or after is None:
        return UNTRACKED
    if jitter(before.keypoints, hand.keypoints, after.keypoints) > config.max_jitter:
        return JITTER
    return None


def judge(hands: list[TeacherHand], width: int, height: int, config: ConfidenceConfig,
          neighbours: tuple[list[TeacherHand], list[TeacherHand]] | None = None) -> str | None:
    """Why an image's labels are not kept, or None when every hand is confident and at
    least one is whole (cut hands, kept with config.min_inside below WHOLE_HAND_SHARE, come
    only beside a whole hand: a frame with nothing but a cut hand is often one whose other
    hand the teacher missed).

    hands: the teacher's hands in a width x height image; neighbours: (previous, next)
    frames' hands for a video frame, None for a still."""
    if not hands:
        return NO_HAND
    for hand in hands:
        problem = hand_problem(hand, width, height, config)
        if problem is None and neighbours is not None:
            problem = temporal_problem(hand, *neighbours, config)
        if problem is not None:
            return problem
    if all(is_cut(hand, width, height) for hand in hands):
        return ONLY_CUT
    return None
