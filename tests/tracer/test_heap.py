"""The heap pad: freed numpy temporaries are reused without new page faults (glibc)."""

from __future__ import annotations

import platform
import resource
import sys
import threading

import numpy as np
import pytest

from engine.tracer.heap import keep_freed_heap

ON_GLIBC_LINUX = sys.platform.startswith("linux") and platform.libc_ver()[0] == "glibc"
TEMPORARIES_MB = 12  # ten arrays of 1.2 MB, as one bounce of a tile allocates
ROUNDS = 40
PAGE_BYTES = resource.getpagesize()
# Without the pad glibc trims and re-maps the heap on every round (measured: all pages fault
# again); with it only the first round maps fresh pages.
MAX_FAULT_FRACTION = 0.2


def _faults_while_churning() -> int:
    """Minor page faults of a worker thread that allocates and frees temporaries in rounds."""
    faults = []

    def churn() -> None:
        before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        for _ in range(ROUNDS):
            batch = [np.empty((50_000, 3)) + 1.0 for _ in range(10)]
            del batch
        faults.append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)

    worker = threading.Thread(target=churn)
    worker.start()
    worker.join()
    return faults[0]


@pytest.mark.skipif(not ON_GLIBC_LINUX, reason="M_TOP_PAD is a glibc malloc setting")
def test_glibc_accepts_the_heap_pad_once_per_process():
    assert keep_freed_heap() is True
    assert keep_freed_heap() is True
    assert keep_freed_heap.cache_info().misses == 1


@pytest.mark.skipif(not ON_GLIBC_LINUX, reason="M_TOP_PAD is a glibc malloc setting")
def test_freed_temporaries_are_reused_without_page_faults():
    keep_freed_heap()
    allocated_pages = ROUNDS * TEMPORARIES_MB * 2**20 / PAGE_BYTES
    faults = _faults_while_churning()
    assert faults < MAX_FAULT_FRACTION * allocated_pages, (
        f"{faults} page faults for {allocated_pages:.0f} pages allocated in {ROUNDS} rounds"
    )
