"""Render time on one worker thread and on one per core, per bundled scene.

Each scene renders at full resolution (its own samples and settings) on one
worker thread and on ``os.cpu_count()`` of them, the best of ``--repeat``
runs each; the speed-up is what the extra cores buy (numpy and Embree release
the GIL in their loops, the Python between them does not).

Run: ./whitted bench threads [--percentage P] [--repeat N] [--tile-size T] [--scenes NAME ...]
"""

from __future__ import annotations

import argparse
import importlib
import os
import time

from tracer_vs_embree import ROOT, load_addon, tracer_scene


def best_seconds(addon, scene, settings, threads: int, repeat: int) -> float:
    renderer_mod = importlib.import_module(addon.__name__ + ".engine.tracer.renderer")
    settings.threads = threads
    best = float("inf")
    for _ in range(repeat):
        renderer = renderer_mod.Renderer(scene, settings)
        start = time.perf_counter()
        for _ in renderer.render_tiles():
            pass
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--percentage", type=int, default=100, help="resolution percentage")
    parser.add_argument("--repeat", type=int, default=3, help="runs per case, the best counts")
    parser.add_argument("--scenes", nargs="*", help="scene names (default: all bundled)")
    parser.add_argument("--tile-size", type=int, help="tile edge in pixels (default: the scene's)")
    args = parser.parse_args()
    addon = load_addon()
    cores = os.cpu_count() or 1
    blends = sorted((ROOT / "sample_blends").glob("*.blend"))
    if args.scenes:
        blends = [b for b in blends if b.stem in args.scenes]
    print(
        f"{'scene':<18} {'size':>9} {'1 thread s':>11} {f'{cores} threads s':>12} {'speed-up':>9}"
    )
    for blend in blends:
        scene, settings = tracer_scene(addon, blend, args.percentage)
        if args.tile_size:
            settings.tile_size = args.tile_size
        one = best_seconds(addon, scene, settings, 1, args.repeat)
        many = best_seconds(addon, scene, settings, cores, args.repeat)
        size = f"{settings.width}x{settings.height}"
        print(f"{blend.stem:<18} {size:>9} {one:>11.3f} {many:>12.3f} {one / many:>9.2f}")


if __name__ == "__main__":
    main()
