"""How much memory this process can still take: the machine's, or its container's limit."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

_MEMINFO = Path("/proc/meminfo")
_CGROUP_V2 = Path("/sys/fs/cgroup")


def _meminfo_available() -> Optional[int]:
    try:
        for line in _MEMINFO.read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None


def _cgroup_headroom() -> Optional[int]:
    try:
        limit = (_CGROUP_V2 / "memory.max").read_text().strip()
        used = int((_CGROUP_V2 / "memory.current").read_text().strip())
    except (OSError, ValueError):
        return None
    if limit == "max":
        return None
    return max(0, int(limit) - used)


def available_memory_bytes() -> Optional[int]:
    """Bytes that can still be allocated, or None where neither Linux source can be read.

    The smaller of /proc/meminfo's MemAvailable and a cgroup v2 memory limit's headroom.
    """
    readings = [value for value in (_meminfo_available(), _cgroup_headroom()) if value is not None]
    return min(readings) if readings else None
