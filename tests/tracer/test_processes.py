"""Tiles rendered in worker processes: the same pixels and counts, errors that reach the
caller, a clean stop, and threads when processes cannot start (issue §11: results do not
depend on the workers)."""

from __future__ import annotations

import pickle
import shutil
import subprocess
import sys
import textwrap
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import scenes
from scenes import settings

from engine.tracer import memory, processes
from engine.tracer.errors import RenderAborted
from engine.tracer.processes import ProcessPool, WorkerFailed
from engine.tracer.renderer import Renderer
from engine.tracer.settings import PROCESS_MIN_SAMPLES, WorkerKind

ROOT = Path(__file__).resolve().parents[2]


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


def run_python(code: str) -> str:
    """Run ``code`` in a fresh interpreter that can import the tracer and the test scenes;
    its output, once it has exited cleanly (within 60 s)."""
    preamble = f"import sys\nsys.path[:0] = [{str(ROOT)!r}, {str(ROOT / 'tests')!r}]\n"
    done = subprocess.run(
        [sys.executable, "-c", preamble + textwrap.dedent(code)],
        capture_output=True,
        text=True,
        check=False,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


def tiles_of(renderer: Renderer):
    """A ``next_tile`` for ProcessPool.stream handing out the renderer's tiles."""
    tiles = renderer.tiles()
    return lambda: tiles.pop() if tiles else None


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
    assert two.moments[0]._integrator is None, "the parent built no Embree scene of its own"
    assert not child_pids(), "the workers are gone once the render returns"


def test_tiles_larger_than_a_pipe_buffer_arrive_whole():
    one = showcase_renderer(1, WorkerKind.THREADS, 128, 64)
    one.settings.tile_size = 64  # 131 kB of pixels per tile, a pipe holds 64 kB
    image = one.render_image()
    two = showcase_renderer(2, WorkerKind.PROCESSES, 128, 64)
    two.settings.tile_size = 64
    np.testing.assert_array_equal(two.render_image().rgba, image.rgba)
    assert two.stats.workers == "2 processes"


def test_automatic_workers_are_threads_below_four_million_samples_and_processes_above():
    small = showcase_renderer(2, WorkerKind.AUTO)
    assert 40 * 30 * 2 < PROCESS_MIN_SAMPLES <= 2048 * 1024 * 2
    list(small.render_tiles())
    assert small.stats.workers == "2 threads"
    large = showcase_renderer(2, WorkerKind.AUTO, 2048, 1024)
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


def test_a_render_stopped_while_its_workers_start_yields_nothing():
    renderer = showcase_renderer(2, WorkerKind.PROCESSES)
    asked = {"times": 0}

    def stop_on_second_question() -> bool:  # the first is before anything starts
        asked["times"] += 1
        return asked["times"] >= 2

    assert list(renderer.render_tiles(should_stop=stop_on_second_question)) == []
    assert renderer.stats.workers == "none (stopped while worker processes started)"
    assert renderer.stats.total_rays == 0 and not child_pids()
    with pytest.raises(RenderAborted):
        ProcessPool(renderer.scene, renderer.settings, 2, should_stop=lambda: True)
    assert not child_pids()


def test_killing_the_pool_stops_a_running_tile_at_once():
    renderer = showcase_renderer(1, WorkerKind.THREADS, 160, 120)
    pool = ProcessPool(renderer.scene, renderer.settings, 1)
    stream = pool.stream(0, tiles_of(renderer))
    next(stream)
    pool.kill()
    with pytest.raises(RenderAborted):
        list(stream)
    pool.close()
    assert pool.processes[0].returncode not in (None, 0), "ended by the kill, not by finishing"


def test_a_worker_that_dies_mid_render_fails_the_render_without_hanging():
    renderer = showcase_renderer(1, WorkerKind.THREADS)
    pool = ProcessPool(renderer.scene, renderer.settings, 1)
    stream = pool.stream(0, tiles_of(renderer))
    next(stream)
    pool.processes[0].kill()  # not a cancel: something else ended it
    with pytest.raises(WorkerFailed, match="a worker process ended"):
        list(stream)
    pool.close()


def test_an_error_inside_a_worker_reaches_the_caller_first_line_first():
    renderer = showcase_renderer(2, WorkerKind.PROCESSES)
    with pytest.raises(WorkerFailed, match=r"^TypeError: .* \(in a worker process\)"):
        list(renderer.render_tiles([(0, 0, 8, 8.5), (8, 0, 16, 8)]))
    assert not child_pids()


class PrintsWhenUnpickled:
    """Rides along in a scene: prints in the worker while the worker reads the scene."""

    def __getstate__(self) -> dict:
        return {"words": "hello from a worker, after its greeting"}

    def __setstate__(self, state: dict) -> None:
        print(state["words"], flush=True)


def test_output_of_a_worker_cannot_reach_the_channel():
    renderer = showcase_renderer(2, WorkerKind.PROCESSES)
    renderer.scene.passenger = PrintsWhenUnpickled()
    image = renderer.render_image()
    assert renderer.stats.workers == "2 processes"
    reference = showcase_renderer(1, WorkerKind.THREADS).render_image()
    np.testing.assert_array_equal(image.rgba, reference.rgba)


def test_a_tracer_that_fails_to_import_in_the_worker_says_why(tmp_path, monkeypatch):
    (tmp_path / "numpy").mkdir()
    (tmp_path / "numpy" / "__init__.py").write_text("raise ImportError('no numpy here')\n")
    monkeypatch.syspath_prepend(str(tmp_path))  # this process has numpy already
    renderer = showcase_renderer(2, WorkerKind.PROCESSES)
    renderer.render_image()
    assert renderer.stats.workers == (
        "2 threads (worker processes did not start: ImportError: no numpy here "
        "(in a worker process))"
    )
    assert not child_pids()


@pytest.mark.parametrize("workers", ["THREADS", "PROCESSES"])
def test_a_render_left_unfinished_at_interpreter_exit_lets_the_interpreter_exit(workers):
    output = run_python(
        f"""
        import scenes
        from engine.tracer.renderer import Renderer
        from engine.tracer.settings import WorkerKind
        settings = scenes.settings(40, 30)
        settings.tile_size, settings.threads = 8, 2
        settings.workers = WorkerKind.{workers}
        tiles = Renderer(scenes.showcase_scene(), settings).render_tiles()
        next(tiles)
        print("leaving with tiles unfinished")
        """
    )
    assert "leaving with tiles unfinished" in output


def test_output_at_interpreter_start_up_cannot_reach_the_channel(tmp_path, monkeypatch):
    (tmp_path / "sitecustomize.py").write_text("print('hello from sitecustomize')\n")
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    renderer = showcase_renderer(2, WorkerKind.PROCESSES)
    image = renderer.render_image()
    assert renderer.stats.workers == "2 processes"
    reference = showcase_renderer(1, WorkerKind.THREADS).render_image()
    np.testing.assert_array_equal(image.rgba, reference.rgba)


def test_writing_to_a_dead_worker_does_not_end_a_process_with_default_sigpipe():
    """Blender may leave SIGPIPE at its default action, which ends the process on a write
    to a closed pipe; the pool's writing threads block it and get EPIPE instead."""
    output = run_python(
        """
        import signal
        signal.signal(signal.SIGPIPE, signal.SIG_DFL)
        import scenes
        from engine.tracer.processes import ProcessPool, WorkerFailed
        from engine.tracer.renderer import Renderer
        renderer = Renderer(scenes.showcase_scene(), scenes.settings(40, 30))
        pool = ProcessPool(renderer.scene, renderer.settings, 1)
        pool.processes[0].kill()
        pool.processes[0].wait()
        tiles = renderer.tiles()
        try:
            list(pool.stream(0, lambda: tiles.pop() if tiles else None))
        except WorkerFailed as error:
            print("survived:", error)
        pool.close()
        """
    )
    assert "survived: a worker process ended: [Errno 32] Broken pipe" in output


@pytest.mark.parametrize(
    "interpreter", [p for p in ("/nonexistent/python", shutil.which("false")) if p]
)
def test_workers_that_cannot_start_fall_back_to_threads_and_say_why(monkeypatch, interpreter):
    reference = showcase_renderer(1, WorkerKind.THREADS).render_image()
    monkeypatch.setattr(sys, "executable", interpreter)
    renderer = showcase_renderer(2, WorkerKind.PROCESSES)
    image = renderer.render_image()
    reason = renderer.stats.workers
    assert reason.startswith("2 threads (worker processes did not start: ")
    assert "did not start: worker processes" not in reason
    np.testing.assert_array_equal(image.rgba, reference.rgba)
    assert not child_pids()


def test_workers_are_as_many_as_half_the_available_memory_holds():
    worker = processes.worker_bytes(10**6, 27_500_000, 4096)
    assert worker == (100 << 20) + 600 * 10**6 + 55_000_000 + 3 * 1024 * 4096  # ~0.8 GB
    assert memory.affordable(8, worker, None) == 8  # unknown: no limit
    assert memory.affordable(8, worker, 2 * 3 * worker) == 3
    assert memory.affordable(8, worker, 2 * 3 * worker - 1) == 2
    assert memory.affordable(8, worker, 10**15) == 8
    assert memory.affordable(8, worker, 0) == 0
    available = memory.available_memory()
    assert available is not None and 2**26 < available < 2**50


@pytest.mark.parametrize("fit", [1, 2])
def test_a_render_starts_only_the_workers_memory_allows(monkeypatch, fit):
    renderer = showcase_renderer(3, WorkerKind.PROCESSES)
    job = (renderer.scene, replace(renderer.settings, threads=1))
    worker = processes.worker_bytes(
        renderer.geometry.triangles.vertices32.shape[0],
        len(pickle.dumps(job, pickle.HIGHEST_PROTOCOL)),
        (8 + 2) * (8 + 2) * 2,  # the largest tile with its adaptive ring, 2 samples
    )
    monkeypatch.setattr(processes, "available_memory", lambda: int(2 * (fit + 0.5) * worker))
    image = renderer.render_image()
    expected = {
        1: "3 threads (worker processes did not start: not enough memory for 2 "
        f"(about {worker / 2**30:.1f} GB each))",
        2: "2 processes (memory allows 2 of 3)",
    }
    assert renderer.stats.workers == expected[fit]
    reference = showcase_renderer(1, WorkerKind.THREADS).render_image()
    np.testing.assert_array_equal(image.rgba, reference.rgba)
    assert not child_pids()


def test_one_worker_per_core_counts_only_the_cores_the_process_may_use():
    """A farm node pins a render to some cores (``taskset``); one per core means those."""
    output = run_python(
        """
        import os
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
        import scenes
        from engine.tracer.renderer import Renderer
        settings = scenes.settings(40, 30)
        settings.tile_size, settings.threads = 8, 0
        renderer = Renderer(scenes.showcase_scene(), settings)
        list(renderer.render_tiles())
        print("workers:", renderer.stats.workers)
        """
    )
    assert "workers: 1 thread" in output


def test_the_memory_estimate_counts_every_instant_of_the_shutter(monkeypatch):
    """Each worker bakes every instant: four instants need four times the triangles."""
    st = settings(40, 30, samples=2, shadow_samples=4)
    st.tile_size, st.threads, st.workers = 8, 2, WorkerKind.PROCESSES
    renderer = Renderer([scenes.showcase_scene()] * 4, st)
    triangles = renderer.geometry.triangles.vertices32.shape[0]
    job = pickle.dumps((renderer.scenes, replace(st, threads=1)), pickle.HIGHEST_PROTOCOL)
    tile = (8 + 2) * (8 + 2) * 2
    one_instant = processes.worker_bytes(triangles, len(job), tile)
    every_instant = processes.worker_bytes(4 * triangles, len(job), tile)
    # room for two workers of one instant each, not for two of all four
    monkeypatch.setattr(processes, "available_memory", lambda: 2 * (one_instant + every_instant))
    assert 2 * 2 * every_instant > 2 * (one_instant + every_instant)
    renderer.render_image()
    assert renderer.stats.workers.startswith("2 threads (worker processes did not start")
