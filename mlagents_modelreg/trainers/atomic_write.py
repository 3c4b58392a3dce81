"""Files that a kill cannot leave half-written.

ML-Agents writes its checkpoint (`torch.save`) and its replay buffer (`open(..., "wb")`) in
place: a run killed during either write (a machine's stop, an out-of-memory kill) leaves a
truncated file where the last good one was, and the run can no longer be resumed. Written
through `replaced_atomically`, the file at the path is always either the previous version or
the new one, whole. Neither write follows a link planted in the results folder: the partial
file is created afresh (a link or file left at its name is removed first) and the rename
replaces a link at `path` itself, never the file it points to.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from typing import BinaryIO


def partial_path(path: str | os.PathLike[str]) -> str:
    """Where the new version of `path` is written before it replaces the old one."""
    return f"{os.fspath(path)}.partial"


@contextlib.contextmanager
def replaced_atomically(path: str | os.PathLike[str]) -> Iterator[BinaryIO]:
    """A binary file to write the new version of `path` to; it replaces `path` once whole.

    The new version goes to `<path>.partial` in the same folder (same file system, so the
    rename is atomic), is flushed to disk, and only then renamed over `path`. If the write
    raises, `path` is left as it was and the partial file is removed; if the process is
    killed, `path` is left as it was and the partial file stays until the next save of the
    same path writes over it (callers whose paths change remove old partial files).

    Args:
        path: The file to replace (or create).

    Yields:
        The open partial file (readable and seekable too, as h5py needs).
    """
    partial = partial_path(path)
    with contextlib.suppress(FileNotFoundError):
        os.unlink(partial)  # left by a kill, or planted: never written through
    flags = os.O_RDWR | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC
    try:
        with os.fdopen(os.open(partial, flags, 0o644), "w+b") as file:
            yield file
            file.flush()
            os.fsync(file.fileno())
        os.replace(partial, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(partial)
        raise
