"""Errors the runtime raises for bad input; each message says what was wrong and what to do.

Every class derives from ``FastHandError`` so a CLI can catch them all, print the
message and exit with code 2 instead of showing a traceback.
"""

from __future__ import annotations


class FastHandError(Exception):
    """Base class of the runtime's user-facing errors."""


class ModelFileError(FastHandError):
    """A model file is missing, is not a FastHand ONNX model, or is the wrong kind."""


class ProviderUnavailableError(FastHandError):
    """The requested execution provider (cuda, tensorrt) cannot run here."""


class FrameFormatError(FastHandError, ValueError):
    """A frame is not an image the runtime can use (empty, wrong dtype or channel count)."""


class SourceError(FastHandError):
    """A frame source (camera, video, image, folder, demo) cannot be opened or read."""


class OutputError(FastHandError):
    """An output file (video, JSON Lines) cannot be written."""
