"""Unlabelled stills under a folder tree: image files and frames sampled from videos.

    unreadable = []
    refs = plan_stills(Path("../shared/data/real_unlabelled"), video_step=15, limit_per_source=200,
                       unreadable=unreadable)
    for still in read_stills(refs, unreadable):
        still.ref.source, still.ref.name, still.image     # image: (H, W, 3) uint8 BGR

Files are found by training.media.find_media (recursively, in path order); a video gives
its frames 0, video_step, 2 * video_step, ... The source of a file is its group there: the
top-level folder under the root it lies in (the root's own name for files directly in it); of
each source at most limit_per_source stills are kept, evenly spaced over its list. Files
that cannot be decoded are skipped and appended to ``unreadable`` (never an exception).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from itertools import groupby
from pathlib import Path

import cv2
import numpy as np

from runtime.errors import SourceError
from runtime.sources import read_image
from training.media import IMAGE, evenly_spaced, find_media

@dataclass(frozen=True)
class StillRef:
    """Where a still comes from: its source (top-level folder), file, and frame index (None for an image)."""

    source: str
    path: Path
    frame: int | None = None

    @property
    def name(self) -> str:
        """The file path, with #frame for a video frame."""
        return str(self.path) if self.frame is None else f"{self.path}#{self.frame}"


@dataclass
class Still:
    """A decoded still: its StillRef and image (H, W, 3) uint8 BGR."""

    ref: StillRef
    image: np.ndarray


@dataclass(frozen=True)
class Unreadable:
    """A file (or video frame) that could not be decoded, and why."""

    path: str
    reason: str


def video_frame_count(path: Path) -> int:
    """Number of frames of a video (counted by decoding when the container does not say); 0 if unreadable."""
    capture = cv2.VideoCapture(str(path))
    try:
        if not capture.isOpened() or not capture.grab():
            return 0
        count = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
        if count > 0:
            return count
        count = 1
        while capture.grab():
            count += 1
        return count
    finally:
        capture.release()


def plan_stills(root: Path, video_step: int, limit_per_source: int, unreadable: list[Unreadable]) -> list[StillRef]:
    """The stills to read under root, grouped by source (see the module docstring).

    Videos that cannot be opened are appended to unreadable.
    """
    if video_step < 1:
        raise ValueError(f"video_step must be at least 1, got {video_step}")
    refs: dict[str, list[StillRef]] = {}
    for media in find_media(root):
        source = refs.setdefault(media.group, [])
        if media.kind == IMAGE:
            source.append(StillRef(media.group, media.path))
            continue
        count = video_frame_count(media.path)
        if count == 0:
            unreadable.append(Unreadable(str(media.path), "cannot read a frame from this video"))
        source.extend(StillRef(media.group, media.path, f) for f in range(0, count, video_step))
    return [ref for source in refs.values() for ref in evenly_spaced(source, limit_per_source)]


def read_video_frames(refs: list[StillRef], unreadable: list[Unreadable]) -> Iterator[Still]:
    """The frames refs name, all of one video, in increasing frame order; decoded in one pass."""
    wanted = sorted(refs, key=lambda r: r.frame)
    capture = cv2.VideoCapture(str(wanted[0].path))
    try:
        index = -1
        for ref in wanted:
            while index < ref.frame and capture.grab():
                index += 1
            ok, frame = capture.retrieve() if index == ref.frame else (False, None)
            if not ok or frame is None:
                unreadable.append(Unreadable(ref.name, "video ended or frame could not be decoded"))
                return
            yield Still(ref, frame)
    finally:
        capture.release()


def read_stills(refs: list[StillRef], unreadable: list[Unreadable]) -> Iterator[Still]:
    """Decode the planned stills in order; undecodable ones are appended to unreadable and skipped."""
    for (path, is_video), group in groupby(refs, key=lambda r: (r.path, r.frame is not None)):
        if is_video:
            yield from read_video_frames(list(group), unreadable)
            continue
        for ref in group:
            try:
                yield Still(ref, read_image(path))
            except SourceError as err:
                unreadable.append(Unreadable(ref.name, str(err)))
