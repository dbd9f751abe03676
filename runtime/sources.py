"""Frame sources: camera, video file, image file, folder of images and the demo clip.

Each source is an iterable of HxWx3 uint8 BGR frames with ``name``, ``fps`` (frames per
second to write videos at) and ``close()``; it is also a context manager. Sources that
cannot open raise SourceError with a message saying what to do; ``open_source(spec)``
picks the source for a CLI argument ("demo", a camera index, a file or a folder).
"""

from __future__ import annotations

import logging
import zipfile
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

from runtime.demo_clip import DEMO_DIR, LABELS_NAME, VIDEO_NAME, DemoFrame, load_labels
from runtime.errors import SourceError

log = logging.getLogger("fasthand")

IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".bmp", ".webp", ".tif", ".tiff", ".ppm", ".pgm")
VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".webm", ".m4v", ".mpg", ".mpeg", ".wmv", ".flv")
DEFAULT_FPS = 30.0
TRUNCATED_FRACTION = 0.9
"""A video that gives fewer than this fraction of the frames its container announces is reported."""
DEMO_FRAMES = 300


class FrameSource:
    """Base of all sources: iterate to get frames, close() when done."""

    name: str = "source"
    fps: float = DEFAULT_FPS
    sequential: bool = True
    """True when consecutive frames show the same scene over time (tracking applies)."""
    frame_name: str | None = None
    """The file the last frame came from, for sources of image files (None for videos and cameras)."""
    skipped: tuple[str, ...] | list[str] = ()
    """Files the source could not decode and left out (folder sources)."""

    def __iter__(self) -> Iterator[np.ndarray]:
        raise NotImplementedError

    def close(self) -> None:
        """Release the device or file (no-op for sources that hold nothing open)."""

    def __enter__(self) -> FrameSource:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def read_image(path: Path) -> np.ndarray:
    """Decode an image file to HxWx3 uint8 BGR; SourceError if it cannot be decoded."""
    data = np.fromfile(str(path), dtype=np.uint8)
    image = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
    if image is None:
        raise SourceError(f"{path}: cannot decode this image (the file is empty, corrupt or truncated, "
                          "or not an image format OpenCV reads)")
    return image


class CameraSource(FrameSource):
    """Frames from a camera device (index as cv2.VideoCapture takes it) until closed.

    A camera that stops delivering frames raises SourceError (a camera never just ends).
    """

    def __init__(self, index: int, width: int | None = None, height: int | None = None) -> None:
        if isinstance(index, bool) or not isinstance(index, int) or index < 0:
            raise SourceError(f"camera index {index!r} is not a camera: give 0, 1, ... (the N of /dev/videoN), "
                              "or --source for a file")
        self.name = f"camera {index}"
        self._capture = cv2.VideoCapture(index)
        if not self._capture.isOpened():
            self._capture.release()
            raise SourceError(f"camera {index} did not open: check that it is connected, that no other program "
                              f"uses it and that you may read it (e.g. /dev/video{index}); try another --device")
        self._capture.set(cv2.CAP_PROP_BUFFERSIZE, 1)  # newest frame, not a queue of old ones (less latency)
        if width:
            self._capture.set(cv2.CAP_PROP_FRAME_WIDTH, width)
        if height:
            self._capture.set(cv2.CAP_PROP_FRAME_HEIGHT, height)
        fps = self._capture.get(cv2.CAP_PROP_FPS)
        self.fps = fps if 0 < fps < 1000 else DEFAULT_FPS

    def __iter__(self) -> Iterator[np.ndarray]:
        delivered = 0
        while True:
            ok, frame = self._capture.read()
            if not ok:
                state = "stopped delivering frames (unplugged?)" if delivered else "opened but delivers no frames"
                raise SourceError(f"{self.name} {state}; check the device and try again")
            delivered += 1
            yield frame

    def close(self) -> None:
        self._capture.release()


class VideoSource(FrameSource):
    """Frames of a video file. Opening reads the first frame, so a corrupt file fails here."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.name = str(self.path)
        if not self.path.is_file():
            raise SourceError(f"{self.path}: no such video file")
        self._capture = cv2.VideoCapture(str(self.path))
        ok, self._first = self._capture.read() if self._capture.isOpened() else (False, None)
        if not ok or self._first is None:
            self._capture.release()
            raise SourceError(f"{self.path}: cannot read a frame from this video (the file is corrupt, empty or "
                              "in a codec this OpenCV build lacks)")
        fps = self._capture.get(cv2.CAP_PROP_FPS)
        self.fps = fps if 0 < fps < 1000 else DEFAULT_FPS

    def __iter__(self) -> Iterator[np.ndarray]:
        announced, read = int(self._capture.get(cv2.CAP_PROP_FRAME_COUNT)), 0
        if self._first is not None:
            first, self._first = self._first, None
            read += 1
            yield first
        while True:
            ok, frame = self._capture.read()
            if not ok:
                break
            read += 1
            yield frame
        if read < announced * TRUNCATED_FRACTION:
            log.warning("%s: read %d frames, the file announces %d: it is truncated or damaged", self.path, read,
                        announced)

    def close(self) -> None:
        self._capture.release()


class ImageSource(FrameSource):
    """A single image file as a one-frame source."""

    sequential = False

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.name = str(self.path)
        self._image = read_image(self.path)

    def __iter__(self) -> Iterator[np.ndarray]:
        self.frame_name = self.path.name
        yield self._image


class FolderSource(FrameSource):
    """The images of a folder in file name order (not recursive), treated as unrelated photos.

    An image that cannot be decoded is skipped with a warning and counted in ``skipped``
    (a list of file names), so one bad file does not stop the folder."""

    sequential = False

    def __init__(self, path: str | Path, fps: float = 10.0) -> None:
        self.path = Path(path)
        self.name = str(self.path)
        self.fps = fps
        self.files = sorted(p for p in self.path.iterdir() if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES)
        if not self.files:
            folders = sorted(p.name for p in self.path.iterdir() if p.is_dir())
            hint = f"; it has sub-folders ({', '.join(folders[:5])}): give one of them" if folders else ""
            raise SourceError(f"{self.path}: folder has no images (looked for {', '.join(IMAGE_SUFFIXES)}){hint}")

    def __iter__(self) -> Iterator[np.ndarray]:
        self.skipped: list[str] = []
        for file in self.files:
            try:
                image = read_image(file)
            except SourceError as exc:
                self.skipped.append(file.name)
                log.warning("skipped %s", exc)
                continue
            self.frame_name = file.name
            yield image


class DemoSource(FrameSource):
    """The demo clip shipped with the runtime (runtime/demo/): no camera needed.

    num_frames frames of a rendered hand moving smoothly; past the clip's end it plays
    again from its first frame. ``samples()`` yields the frames with their true labels.
    """

    name = "demo"

    def __init__(self, num_frames: int = DEMO_FRAMES, folder: Path = DEMO_DIR) -> None:
        if num_frames < 0:
            raise SourceError(f"the demo source needs num_frames >= 0, got {num_frames}")
        self.num_frames = num_frames
        self.video_path, labels_path = Path(folder) / VIDEO_NAME, Path(folder) / LABELS_NAME
        missing = [str(p) for p in (self.video_path, labels_path) if not p.is_file()]
        if missing:
            raise SourceError(f"the demo clip is missing ({', '.join(missing)}): reinstall fasthand, or in a "
                              "checkout run `make demo-clip`")
        try:
            self.labels = load_labels(labels_path)
        except (ValueError, OSError, zipfile.BadZipFile) as exc:
            raise SourceError(f"the demo labels cannot be read ({exc}): run `make demo-clip` again") from None

    def samples(self) -> Iterator[DemoFrame]:
        """Iterator of DemoFrame (image HxWx3 uint8 BGR, hands with true boxes and keypoints)."""
        delivered = 0
        while delivered < self.num_frames:
            with VideoSource(self.video_path) as video:
                for index, image in enumerate(video):
                    if delivered == self.num_frames:
                        return
                    if index >= len(self.labels):
                        raise SourceError(f"{self.video_path} has more frames than its {len(self.labels)} labels: "
                                          "run `make demo-clip` again")
                    yield DemoFrame(image, self.labels.hands(index))
                    delivered += 1

    def __iter__(self) -> Iterator[np.ndarray]:
        for sample in self.samples():
            yield sample.image


def read_frames(spec, max_frames: int = 0) -> tuple[list[np.ndarray], float]:
    """The first max_frames frames (HxWx3 uint8 BGR; 0: all) of the source spec names
    (open_source) and its frames per second; SourceError when it gives none."""
    frames = []
    with open_source(spec) as source:
        for frame in source:
            frames.append(frame)
            if max_frames and len(frames) >= max_frames:
                break
        fps = source.fps
    if not frames:
        raise SourceError(f"{spec}: no frame could be read; is it a video OpenCV can decode?")
    return frames, fps


def open_source(spec, demo_frames: int = DEMO_FRAMES) -> FrameSource:
    """The source a CLI argument names.

    spec: "demo", a camera index (int or digit string), a folder, an image file or a
    video file. Raises SourceError when it does not exist or cannot be opened.
    """
    if isinstance(spec, int) or (isinstance(spec, str) and spec.isdigit()):
        return CameraSource(int(spec))
    if spec == "demo":
        return DemoSource(demo_frames)
    path = Path(spec)
    if path.is_dir():
        return FolderSource(path)
    if not path.is_file():
        raise SourceError(f"{path}: no such file or folder (give a video, an image, a folder of images, "
                          "'demo' or a camera index)")
    suffix = path.suffix.lower()
    if suffix in IMAGE_SUFFIXES:
        return ImageSource(path)
    if suffix in VIDEO_SUFFIXES:
        return VideoSource(path)
    if cv2.imdecode(np.fromfile(str(path), dtype=np.uint8), cv2.IMREAD_COLOR) is not None:
        return ImageSource(path)
    try:
        return VideoSource(path)
    except SourceError:
        raise SourceError(f"{path}: not a video or an image OpenCV can read") from None
