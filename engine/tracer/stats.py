"""Ray counts per kind and time per stage, summed over tiles and threads."""

from __future__ import annotations

import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass, field

RAY_KINDS = ("camera", "shadow", "reflection", "refraction")


@dataclass
class Stats:
    """``seconds`` holds wall-clock times (build, trace); ``stage_seconds`` the time
    spent in each stage of the tracer summed over worker threads (so with two
    workers the stages can add up to twice the wall-clock trace time)."""

    rays: dict[str, int] = field(default_factory=lambda: {k: 0 for k in RAY_KINDS})
    retried: int = 0  # extra casts of missed rays (see Accelerator.retry_misses)
    workers: str = ""  # what rendered the tiles, e.g. "2 processes"
    seconds: dict[str, float] = field(default_factory=dict)
    stage_seconds: dict[str, float] = field(default_factory=dict)
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False, compare=False)

    def __getstate__(self) -> dict:  # pickled to and from worker processes, without the lock
        return {k: v for k, v in self.__dict__.items() if k != "_lock"}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state, _lock=threading.Lock())

    def add_seconds(self, stage: str, seconds: float, wall: bool = False) -> None:
        target = self.seconds if wall else self.stage_seconds
        with self._lock:
            target[stage] = target.get(stage, 0.0) + float(seconds)

    def merge(self, other: Stats) -> None:
        with self._lock:
            for kind, n in other.rays.items():
                self.rays[kind] = self.rays.get(kind, 0) + int(n)
            self.retried += other.retried
            for stage, s in other.stage_seconds.items():
                self.stage_seconds[stage] = self.stage_seconds.get(stage, 0.0) + s

    @contextmanager
    def timed(self, stage: str, wall: bool = False):
        start = time.perf_counter()
        try:
            yield
        finally:
            self.add_seconds(stage, time.perf_counter() - start, wall)

    @property
    def total_rays(self) -> int:
        return sum(self.rays.values())

    def to_dict(self) -> dict:
        return {
            "rays": dict(self.rays),
            "retried": self.retried,
            "workers": self.workers,
            "seconds": dict(self.seconds),
            "stage_seconds": dict(self.stage_seconds),
        }
