"""The two ways an evaluation fails that the user has to know apart."""


class BadInput(Exception):
    """An input the user has to fix (the CLIs' exit code 2)."""


class ExportFailed(Exception):
    """A checkpoint could not be exported to ONNX faithfully (exit code 1)."""
