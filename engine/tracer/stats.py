"""Ray counts per kind and seconds per stage, summed over tiles and threads."""

from __future__ import annotations

import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass, field

RAY_KINDS = ("camera", "shadow", "reflection", "refraction")


@dataclass
class Stats:
    rays: dict[str, int] = field(default_factory=lambda: {k: 0 for k in RAY_KINDS})
    seconds: dict[str, float] = field(default_factory=dict)
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False, compare=False)

    def add_rays(self, counts: dict[str, int]) -> None:
        with self._lock:
            for kind, n in counts.items():
                self.rays[kind] = self.rays.get(kind, 0) + int(n)

    def add_seconds(self, stage: str, seconds: float) -> None:
        with self._lock:
            self.seconds[stage] = self.seconds.get(stage, 0.0) + float(seconds)

    def merge(self, other: Stats) -> None:
        self.add_rays(other.rays)
        for stage, s in other.seconds.items():
            self.add_seconds(stage, s)

    @contextmanager
    def timed(self, stage: str):
        start = time.perf_counter()
        try:
            yield
        finally:
            self.add_seconds(stage, time.perf_counter() - start)

    @property
    def total_rays(self) -> int:
        return sum(self.rays.values())

    def to_dict(self) -> dict:
        return {"rays": dict(self.rays), "seconds": dict(self.seconds)}
