"""replaced_atomically: the file at the path is the old version or the new one, whole."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from mlagents_modelreg.trainers.atomic_write import partial_path, replaced_atomically


def test_the_new_version_replaces_the_old_and_no_partial_file_is_left(tmp_path: Path) -> None:
    path = tmp_path / "checkpoint.pt"
    path.write_bytes(b"old")
    with replaced_atomically(path) as file:
        file.write(b"new version")
        assert path.read_bytes() == b"old"  # not before the write is whole
    assert path.read_bytes() == b"new version"
    assert list(tmp_path.iterdir()) == [path]


def test_a_file_that_did_not_exist_is_created(tmp_path: Path) -> None:
    path = tmp_path / "last_replay_buffer.hdf5"
    with replaced_atomically(path) as file:
        file.write(b"buffer")
    assert path.read_bytes() == b"buffer"


@pytest.mark.parametrize("error", [OSError("disk full"), KeyboardInterrupt()])
def test_a_write_that_raises_leaves_the_old_version(tmp_path: Path, error: BaseException) -> None:
    path = tmp_path / "checkpoint.pt"
    path.write_bytes(b"old")
    with pytest.raises(type(error)), replaced_atomically(path) as file:
        file.write(b"half of the new")
        raise error
    assert path.read_bytes() == b"old"
    assert list(tmp_path.iterdir()) == [path]


def test_a_process_killed_mid_write_leaves_the_old_version(tmp_path: Path) -> None:
    path = tmp_path / "checkpoint.pt"
    path.write_bytes(b"old")
    killed = subprocess.run(
        [
            sys.executable,
            "-c",
            "import os, signal, sys\n"
            "from mlagents_modelreg.trainers.atomic_write import replaced_atomically\n"
            "with replaced_atomically(sys.argv[1]) as file:\n"
            "    file.write(b'half of the new')\n"
            "    file.flush()\n"
            "    os.kill(os.getpid(), signal.SIGKILL)\n",
            str(path),
        ],
        check=False,
    )
    assert killed.returncode == -9
    assert path.read_bytes() == b"old"
    # The next save writes over the killed one's partial file.
    assert Path(partial_path(path)).read_bytes() == b"half of the new"
    with replaced_atomically(path) as file:
        file.write(b"new")
    assert path.read_bytes() == b"new"
    assert list(tmp_path.iterdir()) == [path]
