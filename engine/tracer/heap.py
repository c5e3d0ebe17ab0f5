"""Keep freed heap memory mapped for the next batch of rays (glibc's malloc only).

A wavefront allocates and frees numpy temporaries of 0.1 to 10 MB at every
bounce. Under glibc's defaults such arrays are often mapped and unmapped one
by one (above the mmap threshold), or the free top of a heap is handed back
to the system (above the trim threshold), so the next batch maps the memory
again and takes a page fault for every 4 KB it touches: about 40 000 faults
per render of the bundled Cornell box at 160x120, a quarter of its time, and
worse with two worker threads, which then queue on the kernel's memory-map
lock. Two ``mallopt`` settings keep that memory instead: arrays up to
``MMAP_THRESHOLD_BYTES`` come from the heap, and ``HEAP_PAD_BYTES`` of slack
stays at the top of each heap.

The settings are process-wide and stay for the life of the process (glibc
then stops adapting its mmap threshold, which it would otherwise raise up to
the same 32 MB by itself). The cost is memory: a render thread's heap keeps
its peak size after the render (measured: a thread that held 48 MB of arrays
keeps 46 MB resident, against 0.1 MB without the settings), to be reused by
the next render's threads, so a process holds about its peak per worker
thread until it ends. Handing it back after every render (``malloc_trim``)
made small renders 15-30 % slower, as they then map it again. Where malloc is
not glibc's (macOS, Windows, musl, an interposed jemalloc or tcmalloc)
nothing changes.
"""

from __future__ import annotations

import ctypes
import functools
import sys

M_TOP_PAD, M_MMAP_THRESHOLD = -2, -3  # glibc's mallopt parameter numbers (malloc.h)
HEAP_PAD_BYTES = 64 << 20
MMAP_THRESHOLD_BYTES = 32 << 20  # glibc's own upper limit for its adaptive threshold


@functools.cache
def _glibc() -> ctypes.CDLL | None:
    """The C library when it is glibc's (it has ``mallopt``), else None."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        libc = ctypes.CDLL(None)
        libc.mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    except (OSError, AttributeError):
        return None
    libc.mallopt.restype = ctypes.c_int
    return libc


@functools.cache
def keep_freed_heap() -> bool:
    """Apply both settings once per process; True if glibc accepted them."""
    libc = _glibc()
    if libc is None:
        return False
    threshold = libc.mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)
    return bool(threshold and libc.mallopt(M_TOP_PAD, HEAP_PAD_BYTES))
