"""The images and videos under a source path, grouped by the top folder each lies in.

Used by ``python -m training.distill`` (files to label) and benchmarks/accuracy.py
(unlabelled stills). Suffixes are runtime/sources.py's.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from runtime.errors import InputError
from runtime.sources import IMAGE_SUFFIXES, VIDEO_SUFFIXES

IMAGE, VIDEO = "image", "video"


@dataclass(frozen=True)
class MediaFile:
    """One image or video: path, kind (IMAGE or VIDEO), group (the first folder below the
    source root, or the root's own name for files directly in it) and name (the path
    relative to the root's parent)."""

    path: Path
    kind: str
    group: str
    name: str


def media_kind(path: Path) -> str | None:
    """IMAGE or VIDEO by the file suffix (any case), None for other files."""
    suffix = path.suffix.lower()
    return IMAGE if suffix in IMAGE_SUFFIXES else VIDEO if suffix in VIDEO_SUFFIXES else None


def evenly_spaced(items: list, limit: int) -> list:
    """At most limit items (all when limit is 0), evenly spaced over the list, first and last included."""
    if not limit or len(items) <= limit:
        return items
    return [items[i] for i in np.unique(np.linspace(0, len(items) - 1, limit).round().astype(int))]


def find_media(source: str | Path, limit_per_group: int = 0) -> list[MediaFile]:
    """Images and videos at a file or under a folder (recursively, sorted by path, by group).

    limit_per_group: at most N files of each group, evenly spaced (0 = all). Raises
    FileNotFoundError for a missing path and ValueError when a file is not an image or
    video or a folder holds none."""
    root = Path(source)
    if not root.exists():
        raise InputError(f"source {root} does not exist; give a folder of images/videos or one such file")
    if root.is_file():
        if media_kind(root) is None:
            raise InputError(f"source {root} is neither an image ({', '.join(IMAGE_SUFFIXES)}) "
                             f"nor a video ({', '.join(VIDEO_SUFFIXES)})")
        return [MediaFile(root, media_kind(root), root.stem, root.name)]
    groups: dict[str, list[MediaFile]] = {}
    for path in sorted(p for p in root.rglob("*") if media_kind(p) is not None and p.is_file()):
        relative = path.relative_to(root)
        group = relative.parts[0] if len(relative.parts) > 1 else root.name
        groups.setdefault(group, []).append(MediaFile(path, media_kind(path), group, str(Path(root.name) / relative)))
    if not groups:
        raise InputError(f"source folder {root} holds no images or videos")
    return [media for members in groups.values() for media in evenly_spaced(members, limit_per_group)]
