"""One process per folder: a lock file that names its holder's pid and host.

Two mlagents-learn processes on one run folder (two `--resume` of the same run id, or a grid
started again while an orphaned run still writes there) both train and write the same files:
one's work silently replaces the other's. A run folder (mlagents-learn, for its whole life)
and a grid's results folder (`mlagents-modelreg experiment`) are held with an exclusive
`flock` on a file in the folder, which also records who holds it. The kernel lets go of the
lock when its holder dies, however it dies, so a lock file left by a killed process (its pid
is dead) is stale: the next process takes it over, with a warning naming the dead holder. A
holder that ends normally removes its file.

No ML-Agents import: the grid checks a run's lock before it starts mlagents-learn.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import socket
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Optional

#: The lock of a run folder, held by mlagents-learn while it runs.
RUN_LOCK = "run.lock"
#: The lock of a grid's results folder, held by `mlagents-modelreg experiment` while it runs.
GRID_LOCK = "grid.lock"

#: How long an acquirer retries a held lock before it gives up: a grid that only looks at a
#: lock (:func:`live_holder`) holds it for a moment.
_PATIENCE_S = 1.0


@dataclass(frozen=True)
class Holder:
    """Who holds (or last held) a lock, as its file records it."""

    pid: int
    host: str
    command: str
    since: str

    def describe(self) -> str:
        """`pid 1234 on host NAME (since TIME: COMMAND)`."""
        return f"pid {self.pid} on host {self.host} (since {self.since}: {self.command})"


class FolderHeldError(RuntimeError):
    """Another live process holds the folder's lock.

    Attributes:
        lock_path: The lock file.
        holder: Who holds it (None: the holder has not written its name yet).
    """

    def __init__(self, lock_path: Path, holder: Optional[Holder]) -> None:
        """Names the lock file and its holder in the message."""
        self.lock_path = lock_path
        self.holder = holder
        who = holder.describe() if holder else "a process that has not written its name yet"
        stop = f"; wait for it to end, or stop it (kill {holder.pid})" if holder else ""
        super().__init__(
            f"{lock_path.parent}: expected a folder no other process is using, got one held by"
            f" {who} ({lock_path}){stop}"
        )


def _this_holder() -> Holder:
    return Holder(
        pid=os.getpid(),
        host=socket.gethostname(),
        command=" ".join(sys.argv)[:200],
        since=time.strftime("%Y-%m-%d %H:%M:%S %Z"),
    )


def read_holder(lock_path: Path) -> Optional[Holder]:
    """The holder a lock file records (None: no file, or nothing readable in it)."""
    try:
        data = json.loads(lock_path.read_text())
        return Holder(int(data["pid"]), str(data["host"]), str(data["command"]), str(data["since"]))
    except (OSError, ValueError, KeyError, TypeError):
        return None


def names_open_file(path: Path, descriptor: int) -> bool:
    """Whether `path` is (still) the file open as `descriptor`."""
    try:
        named = os.stat(path, follow_symlinks=False)
    except FileNotFoundError:
        return False
    held = os.fstat(descriptor)
    return (named.st_dev, named.st_ino) == (held.st_dev, held.st_ino)


def _try_lock(lock_path: Path, *, create: bool = True) -> Optional[int]:
    """A descriptor holding the flock on the file at `lock_path`, or None if another holds it.

    A holder removes its file when it lets go: a lock taken on a file no longer at the path
    guards nothing, and is taken again on the file the path names now.

    Raises:
        FileNotFoundError: No file at `lock_path` and `create` is False.
    """
    flags = os.O_RDWR | os.O_NOFOLLOW | os.O_CLOEXEC | (os.O_CREAT if create else 0)
    while True:
        descriptor = os.open(lock_path, flags, 0o644)
        try:
            fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(descriptor)
            return None
        except BaseException:
            os.close(descriptor)
            raise
        if names_open_file(lock_path, descriptor):
            return descriptor
        os.close(descriptor)


class FolderLock:
    """A held folder lock; :meth:`release` lets go of it (the process's end does too)."""

    def __init__(self, lock_path: Path, descriptor: int) -> None:
        """Wraps a descriptor that holds the flock on `lock_path`."""
        self.lock_path = lock_path
        self._descriptor: Optional[int] = descriptor

    @property
    def held(self) -> bool:
        """Whether this lock is still held by this process."""
        return self._descriptor is not None

    def release(self) -> None:
        """Removes the lock file (if it is still this lock's), then lets go; idempotent."""
        if self._descriptor is None:
            return
        descriptor, self._descriptor = self._descriptor, None
        try:
            if names_open_file(self.lock_path, descriptor):
                self.lock_path.unlink()
        except OSError:
            pass  # a file left behind is taken over by the next holder; the lock must go
        finally:
            os.close(descriptor)


def acquire(folder: Path, name: str, *, warn: Callable[[str], None]) -> FolderLock:
    """Takes the lock `folder/name` for this process, or refuses: another live process holds it.

    Args:
        folder: The folder to hold (it must exist).
        name: The lock file's name (:data:`RUN_LOCK`, :data:`GRID_LOCK`).
        warn: Called with one line when a stale lock (its holder died without letting go) is
            taken over.

    Returns:
        The held lock; the file records this process's pid, host and command line.

    Raises:
        FolderHeldError: Another process holds the lock.
    """
    lock_path = folder / name
    deadline = time.monotonic() + _PATIENCE_S
    while (descriptor := _try_lock(lock_path)) is None:
        if time.monotonic() >= deadline:
            raise FolderHeldError(lock_path, read_holder(lock_path))
        time.sleep(0.05)
    try:
        earlier = read_holder(lock_path)
        if earlier is not None and earlier.pid != os.getpid():
            warn(
                f"{lock_path}: taking over a stale lock: {earlier.describe()} held this folder"
                " and ended without letting go (killed?); nothing holds it now"
            )
        record = json.dumps(asdict(_this_holder())).encode()
        os.ftruncate(descriptor, 0)
        os.pwrite(descriptor, record + b"\n", 0)
        os.fsync(descriptor)
    except BaseException:
        os.close(descriptor)
        raise
    return FolderLock(lock_path, descriptor)


def live_holder(folder: Path, name: str) -> Optional[Holder]:
    """Who holds the lock `folder/name` now; None if no live process does.

    Looks by taking the lock for a moment (an acquirer at that moment retries, see
    :func:`acquire`); the stale file of a dead holder is left for the next holder to take over.
    """
    lock_path = folder / name
    if not lock_path.is_file():
        return None
    with contextlib.suppress(FileNotFoundError):
        descriptor = _try_lock(lock_path, create=False)
        if descriptor is not None:
            os.close(descriptor)
            return None
        return read_holder(lock_path) or Holder(0, "?", "?", "?")
    return None
