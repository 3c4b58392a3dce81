"""Freed heap memory goes back to the kernel now and then: replay memory is what the buffer holds.

glibc's malloc keeps the pages of freed blocks in its heap for reuse. An off-policy run frees
a stream of observation-sized arrays (a 9x84x84 float32 observation is 254 KiB, copied several
times per step by ML-Agents), and the free pages between long-lived blocks are never given
back: measured (benchmarks/replay_memory.py, CheetahRunPixels, updates off), the trainer's
peak RSS grew by 116 KiB per stored transition for 62 KiB of uint8 frames. A daemon thread
calls glibc's ``malloc_trim(0)`` every ``MLAGENTS_MODELREG_RELEASE_MEMORY_S`` seconds (default
5; 0 turns it off), which hands every whole free page of the heap back to the kernel. Its
cost is not measurable in an update (benchmarks/allocator.py): the update's own temporaries
are few pages once glibc reuses its heap.

Until 2026-12-18 the plugin fixed glibc's mmap threshold at 128 KiB instead. That gave the
same memory back but made every block of 128 KiB or more a fresh mmap, zero-filled page by
page on first touch and unmapped when freed: every batch tensor of every update. It cost 1.6x
to 2x the CPU time of an update (benchmarks/allocator.py). A user who wants that behaviour
back sets ``MALLOC_MMAP_THRESHOLD_=131072``.
"""

from __future__ import annotations

import ctypes
import functools
import os
import sys
import threading
import time
from collections.abc import Callable
from typing import Optional

from mlagents_envs.logging_util import get_logger

logger = get_logger(__name__)

RELEASE_INTERVAL_VARIABLE = "MLAGENTS_MODELREG_RELEASE_MEMORY_S"
DEFAULT_RELEASE_INTERVAL_S = 5.0
#: Shorter intervals would keep the heap's lock taken most of the time for nothing.
MIN_RELEASE_INTERVAL_S = 0.1

_releaser: Optional[threading.Thread] = None
_lock = threading.Lock()
_releases = 0


def checked_interval_s(value: float, source: str, shown: Optional[str] = None) -> float:
    """``value`` if it is 0 (off) or a finite number of seconds >= 0.1.

    Args:
        value: Seconds between two releases.
        source: What gave the value, for the error message.
        shown: How the message shows the value (the text it was read from); ``repr(value)``
            by default.

    Returns:
        The value.

    Raises:
        ValueError: It is negative, under 0.1 s but not 0, infinite or NaN.
    """
    if value == 0.0 or MIN_RELEASE_INTERVAL_S <= value < float("inf"):
        return value
    raise ValueError(
        f"{source}: expected 0 (no release) or a number of seconds >= "
        f"{MIN_RELEASE_INTERVAL_S}, got {shown if shown is not None else repr(value)}"
    )


def release_interval_s(environment: Optional[dict[str, str]] = None) -> float:
    """Seconds between two releases, from ``MLAGENTS_MODELREG_RELEASE_MEMORY_S``.

    Args:
        environment: The variables to read; ``os.environ`` by default.

    Returns:
        The variable's value, 5 when it is unset or empty, 0 for no release.

    Raises:
        ValueError: The variable is not 0 or a finite number of seconds >= 0.1.
    """
    text = (os.environ if environment is None else environment).get(RELEASE_INTERVAL_VARIABLE)
    if text is None or not text.strip():
        return DEFAULT_RELEASE_INTERVAL_S
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    return checked_interval_s(value, RELEASE_INTERVAL_VARIABLE, shown=repr(text))


@functools.cache
def _malloc_trim() -> Optional[Callable[[int], int]]:
    """glibc's ``malloc_trim``, or None where there is none (not Linux, musl)."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        function = ctypes.CDLL(None).malloc_trim  # the C library the interpreter runs on
    except (OSError, AttributeError):
        return None
    function.argtypes = [ctypes.c_size_t]
    function.restype = ctypes.c_int
    return function


def releases_so_far() -> int:
    """How many times the thread has released free memory in this process."""
    return _releases


def start_releasing_free_memory(interval_s: Optional[float] = None) -> bool:
    """Starts the daemon thread that releases free heap memory every ``interval_s`` seconds.

    glibc's ``malloc_trim`` is thread-safe (it locks each arena in turn) and ctypes drops the
    GIL for the call, so the trainer's thread goes on meanwhile; glibc's fork takes every
    arena lock first, so an environment worker is never forked in the middle of a release,
    and it does not inherit the thread. Calling it again does nothing.

    Args:
        interval_s: Seconds between releases (0 or >= 0.1);
            ``MLAGENTS_MODELREG_RELEASE_MEMORY_S`` (default 5) when None. 0 starts nothing.

    Returns:
        Whether a thread is running now (False when off, off glibc, or the variable is bad:
        that is logged, naming the variable, and the run goes on without the release).

    Raises:
        ValueError: An ``interval_s`` given here is not 0 or a number of seconds >= 0.1.
    """
    global _releaser
    if interval_s is None:
        try:
            interval_s = release_interval_s()
        except ValueError as error:
            logger.error(f"{error}; freed memory is not released in this run")
            return False
    else:
        checked_interval_s(interval_s, "interval_s")
    malloc_trim = _malloc_trim()
    if interval_s == 0.0 or malloc_trim is None:
        return False
    with _lock:
        if _releaser is not None and _releaser.is_alive():
            return True

        def release_periodically() -> None:
            global _releases
            while True:
                time.sleep(interval_s)
                malloc_trim(0)
                _releases += 1

        _releaser = threading.Thread(
            target=release_periodically, name="mlagents-modelreg-release-memory", daemon=True
        )
        _releaser.start()
    return True
