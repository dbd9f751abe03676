"""No output may overwrite an input or another output: one check for every command line.

    check_outputs(inputs={"--source": "clip.mp4"}, outputs={"--output": "clip.mp4", "--json": "a.jsonl"})
    -> OutputError: --output clip.mp4 is the same file as --source clip.mp4 ...

Two paths are the same file when they resolve to one path (symlinks followed, ".."
removed) or, when both exist, when they are one inode (hard links, bind mounts). An
output folder (e.g. a report or dataset folder) must not hold an input either.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

from runtime.errors import OutputError

PathLike = str | os.PathLike


def same_file(a: PathLike, b: PathLike) -> bool:
    """True when a and b name one file: the same resolved path, or the same inode."""
    first, second = Path(a), Path(b)
    if first.resolve() == second.resolve():
        return True
    try:
        return os.path.samefile(first, second)
    except OSError:
        return False


def inside(path: PathLike, folder: PathLike) -> bool:
    """True when path is the folder itself or lies below it (after resolving both)."""
    resolved, root = Path(path).resolve(), Path(folder).resolve()
    return resolved == root or root in resolved.parents


def check_outputs(inputs: Mapping[str, PathLike | None], outputs: Mapping[str, PathLike | None],
                  output_folders: Mapping[str, PathLike | None] | None = None) -> None:
    """Raise OutputError when an output file is an input or another output, or when an
    output folder holds an input.

    inputs / outputs / output_folders: {flag: path}; None or "" (options not given) are
    skipped, as are inputs that do not exist (a camera index, "demo": nothing to destroy).
    """
    given_inputs = {flag: path for flag, path in inputs.items() if path and Path(path).exists()}
    given_outputs = [(flag, path) for flag, path in outputs.items() if path]
    for index, (flag, path) in enumerate(given_outputs):
        for in_flag, in_path in given_inputs.items():
            if same_file(path, in_path):
                raise OutputError(f"{flag} {path} is the same file as {in_flag} {in_path}: writing it would destroy "
                                  f"the input; choose another {flag} path")
        for other_flag, other in given_outputs[:index]:
            if same_file(path, other):
                raise OutputError(f"{flag} {path} and {other_flag} {other} are the same file: one would overwrite "
                                  f"the other; give them different paths")
    for flag, folder in (output_folders or {}).items():
        if not folder:
            continue
        for in_flag, in_path in given_inputs.items():
            if inside(in_path, folder):
                raise OutputError(f"{flag} {folder} holds {in_flag} {in_path}: writing there could overwrite the "
                                  f"input; choose a folder outside it")


def check_writable(flag: str, path: PathLike | None) -> None:
    """OutputError unless the file at path can be created or appended to (its folders are
    made; a file created only for the test is removed). Checked before the work starts, so a
    long run never fails at its end for an output path. None / "" is skipped."""
    if not path:
        return
    target = Path(path)
    blocking = next((p for p in target.parents if p.exists() and not p.is_dir()), None)
    if blocking is not None:
        raise OutputError(f"{flag} {target}: {blocking} is a file, not a folder; choose another {flag} path")
    existed = target.exists()
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        with open(target, "ab"):
            pass
    except OSError as exc:
        raise OutputError(f"{flag} {target} cannot be written ({exc.strerror or exc}); "
                          f"choose another {flag} path") from None
    if not existed:
        target.unlink()
