"""Output files of the camera CLI: an annotated video and a JSON Lines file of results.

The video is finished on close(); each JSON Lines record reaches the file when it is
written. Either way an interrupted run leaves readable files.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import cv2
import numpy as np

from runtime.errors import OutputError

MIN_VIDEO_SIDE = 2
"""Smallest frame side the video encoders take."""
FOURCC = {".mp4": "mp4v", ".m4v": "mp4v", ".mov": "mp4v", ".avi": "MJPG", ".mkv": "MJPG"}


def readable_video(path: Path) -> bool:
    """True when OpenCV opens the video file at path and decodes its first frame."""
    if not path.is_file() or path.stat().st_size == 0:
        return False
    capture = cv2.VideoCapture(str(path))
    try:
        return capture.isOpened() and capture.read()[0]
    finally:
        capture.release()


class VideoOutput:
    """Writes BGR frames to a video file; the size is fixed by the first frame (later frames are resized)."""

    def __init__(self, path: str | Path, fps: float) -> None:
        self.path = Path(path)
        suffix = self.path.suffix.lower()
        if suffix not in FOURCC:
            raise OutputError(f"{self.path}: unsupported video type {suffix!r}; use one of {', '.join(FOURCC)}")
        self.fps = fps
        self.frames = 0
        self._writer: cv2.VideoWriter | None = None
        self._size: tuple[int, int] | None = None

    def write(self, frame: np.ndarray) -> None:
        """Append one HxWx3 uint8 BGR frame."""
        if self._writer is None:
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise OutputError(f"{self.path}: cannot create the video's folder ({exc.strerror or exc})") from None
            self._size = (frame.shape[1], frame.shape[0])
            fourcc = cv2.VideoWriter_fourcc(*FOURCC[self.path.suffix.lower()])
            self._writer = cv2.VideoWriter(str(self.path), fourcc, self.fps, self._size)
            if not self._writer.isOpened():
                raise OutputError(f"{self.path}: {self._why_not_opened()}")
        if (frame.shape[1], frame.shape[0]) != self._size:
            frame = cv2.resize(frame, self._size, interpolation=cv2.INTER_AREA)
        self._writer.write(frame)
        self.frames += 1

    def _why_not_opened(self) -> str:
        """Why OpenCV refused to open the writer: the folder, or the frame size."""
        if not os.access(self.path.parent, os.W_OK):
            return "cannot write this video: its folder is not writable; choose another --output"
        width, height = self._size
        return (f"OpenCV cannot encode {width}x{height} frames as {FOURCC[self.path.suffix.lower()]} video "
                f"(frames must be at least {MIN_VIDEO_SIDE}x{MIN_VIDEO_SIDE}); write --json only, or use larger frames")

    def close(self) -> None:
        """Finish the file (writes the container index) and read it back; safe to call twice.

        OutputError when the finished file holds no readable frame although frames were
        written (a full disk, a write error the encoder did not report)."""
        if self._writer is None:
            return
        self._writer.release()
        self._writer = None
        if self.frames and not readable_video(self.path):
            raise OutputError(f"{self.path}: the video was not written properly ({self.frames} frames sent, the file "
                              "cannot be read back; is the disk full?)")


class JsonLinesOutput:
    """Writes one JSON object a line, each line straight to the file (no buffer).

    A failed write (a full disk, /dev/full) truncates the file back to its last whole line,
    where the filesystem allows, and raises OutputError: the file never ends in half a line
    and the lines already written stay.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.lines = 0
        self._size = 0
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._file = open(self.path, "wb", buffering=0)
        except OSError as exc:
            raise OutputError(f"{self.path}: cannot write the JSON Lines file ({exc.strerror})") from None

    def write(self, record: dict) -> None:
        """Append one record as a line; OutputError (file cut back to whole lines) when it fails."""
        data = (json.dumps(record, separators=(",", ":"), allow_nan=False) + "\n").encode("utf-8")
        try:
            written = 0
            while written < len(data):
                written += self._file.write(data[written:])
        except OSError as exc:
            self._cut_to_whole_lines()
            raise OutputError(f"{self.path}: writing the JSON Lines file failed ({exc.strerror}); it keeps the "
                              f"{self.lines} whole lines written before") from None
        self._size += len(data)
        self.lines += 1

    def _cut_to_whole_lines(self) -> None:
        try:
            os.ftruncate(self._file.fileno(), self._size)
        except OSError:  # not a regular file (a device, a pipe): nothing to cut back
            pass

    def close(self) -> None:
        """Close the file; safe to call twice."""
        if not self._file.closed:
            self._file.close()
