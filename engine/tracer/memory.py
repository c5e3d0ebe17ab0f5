"""How much memory a render may take: what the system has available, and what baked
geometry costs."""

from __future__ import annotations

import os
import sys

# Per baked triangle (instances counted): its table and its share of the Embree BVH, measured
# as the peak of worker processes on flat grids of 0.18 and 0.98 million triangles.
BAKED_TRIANGLE_BYTES = 600
MEMORY_SHARE = 0.5  # of the memory available, what a render's copies of the scene may take


def available_memory() -> int | None:
    """Bytes of memory available to new processes, or None where that is unknown: Linux's
    MemAvailable (or what a cgroup limit leaves, if less), Windows' available physical
    memory, elsewhere (macOS) the physical memory."""
    try:
        if sys.platform.startswith("linux"):
            return _linux_available()
        if sys.platform == "win32":
            return _windows_available()
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except Exception:  # noqa: BLE001 - unknown memory only lifts the limit
        return None


def _linux_available() -> int | None:
    with open("/proc/meminfo") as meminfo:
        fields = dict(line.split(":", 1) for line in meminfo if ":" in line)
    available = int(fields["MemAvailable"].split()[0]) * 1024
    cgroup = "/sys/fs/cgroup/"
    if os.path.exists(cgroup + "memory.max"):
        with open(cgroup + "memory.max") as limit, open(cgroup + "memory.current") as used:
            cap = limit.read().strip()
            if cap != "max":
                available = min(available, int(cap) - int(used.read()))
    return available


def _windows_available() -> int | None:
    import ctypes

    class MemoryStatus(ctypes.Structure):  # MEMORYSTATUSEX
        _fields_ = [("length", ctypes.c_ulong), ("load", ctypes.c_ulong)] + [
            (name, ctypes.c_ulonglong)
            for name in ("total", "available", "page_total", "page_free")
            + ("virtual_total", "virtual_free", "extended")
        ]

    status = MemoryStatus(length=ctypes.sizeof(MemoryStatus))
    if not ctypes.windll.kernel32.GlobalMemoryStatusEx(ctypes.byref(status)):
        return None
    return int(status.available)


def affordable(count: int, each: int, available: int | None) -> int:
    """How many of ``count`` copies of ``each`` bytes fit in ``MEMORY_SHARE`` of
    ``available`` bytes (all of them when that is unknown)."""
    if available is None:
        return count
    return max(0, min(count, int(MEMORY_SHARE * available // each)))
