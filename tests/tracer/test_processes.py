"""Tiles rendered in worker processes: the same pixels and counts, a clean stop, and threads
when processes cannot start (issue §11: results do not depend on the workers)."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import numpy as np
import pytest
import scenes
from scenes import settings

from engine.tracer.renderer import Renderer
from engine.tracer.settings import PROCESS_MIN_SAMPLES, WorkerKind


def showcase_renderer(
    threads: int, workers: WorkerKind, width: int = 40, height: int = 30
) -> Renderer:
    """Mirror, glass and three soft lights at 2 samples, in 8 px tiles."""
    st = settings(width, height, samples=2, shadow_samples=4)
    st.tile_size, st.threads, st.workers = 8, threads, workers
    return Renderer(scenes.showcase_scene(), st)


def child_pids() -> set[int]:
    """Live child processes of this process (Linux: /proc)."""
    pids = set()
    for children in Path(f"/proc/{Path('/proc/self').resolve().name}/task").glob("*/children"):
        pids.update(int(pid) for pid in children.read_text().split())
    return pids


def test_worker_processes_render_the_pixels_and_counts_of_one_thread():
    one = showcase_renderer(1, WorkerKind.THREADS)
    image = one.render_image()
    two = showcase_renderer(2, WorkerKind.PROCESSES)
    image_two = two.render_image()
    assert two.stats.workers == "2 processes" and one.stats.workers == "1 thread"
    for name in ("rgba", "depth", "normal"):
        np.testing.assert_array_equal(getattr(image_two, name), getattr(image, name))
    assert np.isfinite(image_two.rgba).all()
    assert two.stats.rays == one.stats.rays and two.stats.retried == one.stats.retried
    assert two.stats.stage_seconds["tile"] > 0.0
    assert not child_pids(), "the workers are gone once the render returns"


def test_automatic_workers_are_threads_below_a_million_samples_and_processes_above():
    small = showcase_renderer(2, WorkerKind.AUTO)
    assert 40 * 30 * 2 < PROCESS_MIN_SAMPLES <= 1024 * 512 * 2
    list(small.render_tiles())
    assert small.stats.workers == "2 threads"
    large = showcase_renderer(2, WorkerKind.AUTO, 1024, 512)
    tiles = large.render_tiles()
    next(tiles)
    tiles.close()
    assert large.stats.workers == "2 processes"
    assert not child_pids()


def test_cancelling_a_process_render_keeps_finished_tiles_and_ends_the_workers():
    full = {(t.x0, t.y0): t.rgba for t in showcase_renderer(1, WorkerKind.THREADS).render_tiles()}
    renderer = showcase_renderer(2, WorkerKind.PROCESSES)
    written = {"tiles": 0}
    finished = []
    for tile in renderer.render_tiles(should_stop=lambda: written["tiles"] >= 2):
        written["tiles"] += 1
        finished.append(tile)
    assert 2 <= len(finished) < len(full)
    for tile in finished:
        np.testing.assert_array_equal(tile.rgba, full[(tile.x0, tile.y0)])
    assert not child_pids(), "a cancelled render leaves no worker behind"


def test_leaving_a_process_render_early_ends_the_workers():
    renderer = showcase_renderer(2, WorkerKind.PROCESSES)
    tiles = renderer.render_tiles()
    next(tiles)
    tiles.close()
    assert not child_pids()


@pytest.mark.parametrize("interpreter", ["/nonexistent/python", shutil.which("false")])
def test_workers_that_cannot_start_fall_back_to_threads_and_say_why(monkeypatch, interpreter):
    reference = showcase_renderer(1, WorkerKind.THREADS).render_image()
    monkeypatch.setattr(sys, "executable", interpreter)
    renderer = showcase_renderer(2, WorkerKind.PROCESSES)
    image = renderer.render_image()
    assert renderer.stats.workers.startswith("2 threads (worker processes did not start: ")
    np.testing.assert_array_equal(image.rgba, reference.rgba)
    assert not child_pids()
