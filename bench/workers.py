"""Render time on one worker, on one thread per core and on one process per core.

Each scene renders (its own samples and settings, ``--percentage`` of its size)
on one worker thread, on one thread per usable core and on as many worker
processes, the best of ``--repeat`` runs each. The process times include
starting the processes (printed apart as ``start s``). The speed-ups are what
the extra cores buy: threads share one interpreter (numpy and Embree release
the GIL in their loops, the Python between them does not), processes do not.

Run: ./whitted bench workers [--percentage P] [--repeat N] [--tile-size T] [--scenes NAME ...]
"""

from __future__ import annotations

import argparse
import importlib
import time

from tracer_vs_embree import bundled_blends, load_addon, tracer_scene


def best_seconds(addon, scene, settings, threads: int, kind: str, repeat: int):
    """Best wall seconds of ``repeat`` renders, and that render's process start-up seconds."""
    renderer_mod = importlib.import_module(addon.__name__ + ".engine.tracer.renderer")
    settings_mod = importlib.import_module(addon.__name__ + ".engine.tracer.settings")
    settings.threads, settings.workers = threads, settings_mod.WorkerKind[kind]
    best = (float("inf"), 0.0)
    for _ in range(repeat):
        renderer = renderer_mod.Renderer(scene, settings)
        start = time.perf_counter()
        for _ in renderer.render_tiles():
            pass
        seconds = time.perf_counter() - start
        if kind == "PROCESSES" and renderer.stats.workers != f"{threads} processes":
            raise SystemExit(f"worker processes did not run: {renderer.stats.workers}")
        if seconds < best[0]:
            best = (seconds, renderer.stats.seconds.get("start workers", 0.0))
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--percentage", type=int, default=100, help="resolution percentage")
    parser.add_argument("--repeat", type=int, default=3, help="runs per case, the best counts")
    parser.add_argument("--scenes", nargs="*", help="scene names (default: all bundled)")
    parser.add_argument("--tile-size", type=int, help="tile edge in pixels (default: the scene's)")
    args = parser.parse_args()
    addon = load_addon()
    cores = importlib.import_module(addon.__name__ + ".engine.tracer.renderer").usable_cores()
    blends = bundled_blends(args.scenes)
    print(
        f"{'scene':<18} {'size':>9} {'1 thread s':>11} {f'{cores} threads s':>12} "
        f"{'speed-up':>9} {f'{cores} processes s':>14} {'start s':>8} {'speed-up':>9}"
    )
    for blend in blends:
        scene, settings = tracer_scene(addon, blend, args.percentage)
        if args.tile_size:
            settings.tile_size = args.tile_size
        one, _ = best_seconds(addon, scene, settings, 1, "THREADS", args.repeat)
        threads, _ = best_seconds(addon, scene, settings, cores, "THREADS", args.repeat)
        processes, start = best_seconds(addon, scene, settings, cores, "PROCESSES", args.repeat)
        size = f"{settings.width}x{settings.height}"
        print(
            f"{blend.stem:<18} {size:>9} {one:>11.3f} {threads:>12.3f} {one / threads:>9.2f} "
            f"{processes:>14.3f} {start:>8.3f} {one / processes:>9.2f}"
        )


if __name__ == "__main__":
    main()
