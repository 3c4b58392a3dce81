"""Large arrays go straight to the kernel, so replay memory is what the buffer holds.

glibc's malloc serves blocks of 128 KiB and more with mmap, and returns them to the kernel
when they are freed, but it raises that threshold each time such a block is freed (up to 32
MiB). An off-policy run frees a stream of observation-sized arrays (a 9x84x84 float32
observation is 254 KiB, copied several times per step by ML-Agents), so after the first few
they come from the heap, and the heap's holes between long-lived blocks are never given back.
Measured (benchmarks/replay_memory.py, CheetahRunPixels, no updates): the trainer's peak RSS
grew by 116 KiB per stored transition with the default, 71 KiB with the threshold fixed at
128 KiB, for 62 KiB of uint8 frames. A user's own MALLOC_MMAP_THRESHOLD_ is left alone.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys

M_MMAP_THRESHOLD = -3  # mallopt parameter (malloc.h)
MMAP_THRESHOLD_BYTES = 128 * 1024  # glibc's default starting threshold, kept fixed


def fix_mmap_threshold() -> bool:
    """Fixes glibc's mmap threshold in this process and its later forks.

    Returns:
        Whether it was set (False off Linux/glibc, or where the user set it).
    """
    if not sys.platform.startswith("linux") or "MALLOC_MMAP_THRESHOLD_" in os.environ:
        return False
    name = ctypes.util.find_library("c")
    if name is None:
        return False
    try:
        mallopt = ctypes.CDLL(name).mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    mallopt.restype = ctypes.c_int
    return bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES))
