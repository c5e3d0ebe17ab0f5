"""Keep freed heap memory mapped for the next batch of rays (glibc's malloc only).

A wavefront allocates and frees numpy temporaries of 0.1 to 10 MB at every
bounce. glibc's malloc returns the free top of its heap to the system as soon
as it exceeds the trim threshold, so the next batch maps the memory again and
takes a page fault for every 4 KB it touches: about 40 000 faults per render
of the bundled Cornell box at 160x120, a quarter of its time, and worse with
two worker threads, which then queue on the kernel's memory-map lock.
``M_TOP_PAD`` makes malloc keep ``HEAP_PAD_BYTES`` of slack at the top of each
heap instead, so temporaries reuse pages that are already mapped. The cost is
up to that much freed memory kept resident per malloc arena the render
threads use. Elsewhere (macOS, Windows, musl) nothing is changed.
"""

from __future__ import annotations

import ctypes
import functools
import sys

M_TOP_PAD = -2  # glibc's mallopt parameter number (malloc.h)
HEAP_PAD_BYTES = 64 << 20


@functools.cache
def keep_freed_heap() -> bool:
    """Ask glibc's malloc, once per process, to keep a heap pad; True if it accepted."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    mallopt.restype = ctypes.c_int
    return bool(mallopt(M_TOP_PAD, HEAP_PAD_BYTES))
