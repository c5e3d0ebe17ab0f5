"""The heap settings: freed numpy temporaries are reused without new page faults (glibc)."""

from __future__ import annotations

import os
import platform
import resource
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from engine.tracer.heap import keep_freed_heap

GLIBC_MALLOC = (
    sys.platform.startswith("linux")
    and platform.libc_ver()[0] == "glibc"
    and "LD_PRELOAD" not in os.environ  # no interposed allocator
)
TEMPORARIES_MB = 12  # ten arrays of 1.2 MB, as one bounce of a tile allocates
ROUNDS = 40
PAGE_BYTES = resource.getpagesize()
# Without the settings glibc maps the arrays afresh in every round (measured: ~all pages fault
# again); with them only the first round maps new pages.
MAX_FAULT_FRACTION = 0.2

needs_glibc = pytest.mark.skipif(not GLIBC_MALLOC, reason="mallopt settings of glibc's malloc")


def _churn_faults() -> int:
    """Minor page faults of the calling thread while it allocates and frees temporaries."""
    before = resource.getrusage(resource.RUSAGE_THREAD).ru_minflt
    for _ in range(ROUNDS):
        with np.errstate(invalid="ignore"):  # reused memory may hold NaN bit patterns
            batch = [np.empty((50_000, 3)) + 1.0 for _ in range(10)]
        del batch
    return resource.getrusage(resource.RUSAGE_THREAD).ru_minflt - before


def _worker_faults() -> int:
    faults = []
    worker = threading.Thread(target=lambda: faults.append(_churn_faults()))
    worker.start()
    worker.join()
    return faults[0]


@needs_glibc
def test_glibc_accepts_the_heap_settings_once_per_process():
    assert keep_freed_heap() is True
    assert keep_freed_heap() is True
    assert keep_freed_heap.cache_info().misses == 1


@needs_glibc
@pytest.mark.parametrize("where", ["worker thread", "main thread"])
def test_freed_temporaries_are_reused_without_page_faults(where):
    keep_freed_heap()
    allocated_pages = ROUNDS * TEMPORARIES_MB * 2**20 / PAGE_BYTES
    faults = _worker_faults() if where == "worker thread" else _churn_faults()
    assert faults < MAX_FAULT_FRACTION * allocated_pages, (
        f"{faults} page faults in the {where} for {allocated_pages:.0f} pages in {ROUNDS} rounds"
    )


# Run in a fresh interpreter: what a finished thread's heap keeps depends on which arenas
# earlier threads of the same process left behind.
KEPT_BY_A_FINISHED_THREAD = """
import resource
import sys
import threading
import numpy as np
from engine.tracer.heap import keep_freed_heap

def resident_mb():
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * resource.getpagesize() / 2**20

def render_like():
    held = [np.ones((200_000, 3)) for _ in range(10)]  # 10 x 4.8 MB at once, then freed
    del held

if sys.argv[1] == "keep":
    keep_freed_heap()
before = resident_mb()
worker = threading.Thread(target=render_like)
worker.start()
worker.join()
print(resident_mb() - before)
"""


def _kept_mb(mode: str) -> float:
    out = subprocess.run(
        [sys.executable, "-c", KEPT_BY_A_FINISHED_THREAD, mode],
        check=False,
        cwd=Path(__file__).resolve().parents[2],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stderr
    return float(out.stdout)


@needs_glibc
def test_the_heap_a_render_thread_used_stays_mapped_after_it_ends_as_documented():
    """The cost heap.py states: about the thread's peak stays resident (46 MB of 48 MB
    measured), where glibc's defaults give nearly all of it back."""
    assert _kept_mb("keep") > 30.0
    assert _kept_mb("default") < 10.0
