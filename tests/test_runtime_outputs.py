"""JSON Lines output: a failed write leaves only whole lines and a clear OutputError."""

import errno
import json
import subprocess
import sys
from pathlib import Path

import pytest

from runtime.errors import OutputError
from runtime.outputs import JsonLinesOutput


class HalfFullFile:
    """A raw file that takes the first `room` bytes, then fails as a full disk does."""

    def __init__(self, inner, room: int) -> None:
        self.inner, self.room = inner, room

    def write(self, data: bytes) -> int:
        if self.room <= 0:
            raise OSError(errno.ENOSPC, "No space left on device")
        part = data[:self.room]
        self.room -= len(part)
        return self.inner.write(part)

    def __getattr__(self, name):
        return getattr(self.inner, name)


def test_a_full_disk_keeps_the_whole_lines_and_says_so(tmp_path):
    path = tmp_path / "out.jsonl"
    out = JsonLinesOutput(path)
    out.write({"frame": 0})
    out.write({"frame": 1})
    out._file = HalfFullFile(out._file, room=5)              # the disk fills in the middle of the third line
    with pytest.raises(OutputError, match="No space left.*2 whole lines"):
        out.write({"frame": 2, "hands": []})
    out.close()
    assert [json.loads(line) for line in path.read_text().splitlines()] == [{"frame": 0}, {"frame": 1}]
    assert path.read_bytes().endswith(b"\n")


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full (Linux)")
def test_camera_cli_on_dev_full_is_one_line_and_exit_2(exported_models):
    done = subprocess.run([sys.executable, "-m", "runtime.camera", "--source", "demo", "--headless", "--max-frames",
                           "3", "--exports", str(exported_models), "--json", "/dev/full"], capture_output=True,
                          text=True, timeout=120, cwd=Path(__file__).resolve().parent.parent)
    assert done.returncode == 2
    assert "No space left on device" in done.stderr and "Traceback" not in done.stderr


def test_a_video_that_cannot_be_read_back_is_an_error(tmp_path):
    import numpy as np
    from runtime.outputs import VideoOutput

    out = VideoOutput(tmp_path / "clip.mp4", 30.0)
    for _ in range(3):
        out.write(np.full((48, 64, 3), 120, np.uint8))
    class FullDiskWriter:
        """Finishes the real writer, then leaves what a full filesystem leaves behind: nothing."""

        def __init__(self, inner):
            self.inner = inner

        def release(self):
            self.inner.release()
            (tmp_path / "clip.mp4").write_bytes(b"")

    out._writer = FullDiskWriter(out._writer)
    with pytest.raises(OutputError, match="3 frames sent, the file cannot be read back"):
        out.close()
    good = VideoOutput(tmp_path / "good.mp4", 30.0)
    good.write(np.full((48, 64, 3), 120, np.uint8))
    good.close()


def test_frames_too_small_to_encode_name_the_size_not_the_folder(tmp_path):
    import numpy as np
    from runtime.outputs import VideoOutput

    with pytest.raises(OutputError, match="cannot encode 1x1 frames"):
        VideoOutput(tmp_path / "tiny.mp4", 30.0).write(np.zeros((1, 1, 3), np.uint8))
