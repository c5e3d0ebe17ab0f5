"""Tracer throughput against raw Embree on the same rays, and peak memory per tile size.

For each bundled scene the tracer renders single-threaded while every Embree
call is recorded; the same rays are then cast again through raw embreex in
the same process, each timed as the best of ``--repeat`` runs. The ratio
``tracer / embree`` is what shading, sampling and bookkeeping cost on top of
the ray casts (target: at most 2). Peak memory (tracemalloc, numpy buffers
included) is measured for four image sizes at three tile sizes: it should follow
the tile size, not the image size.

Run: ./whitted bench tracer_vs_embree [--percentage P] [--repeat N] [--scenes NAME ...]
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import time
import tracemalloc
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def load_addon():
    """The repository loaded and registered as the add-on, via the CLI's loader."""
    spec = importlib.util.spec_from_file_location("whitted_cli", ROOT / "engine" / "cli.py")
    cli = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cli)
    return cli.load_addon()


def bundled_blends(names: list[str] | None = None) -> list[Path]:
    """The sample scenes, or those of them named in ``names``."""
    blends = sorted((ROOT / "sample_blends").glob("*.blend"))
    return [b for b in blends if b.stem in names] if names else blends


def tracer_scene(addon, blend: Path, percentage: int):
    import bpy

    bpy.ops.wm.open_mainfile(filepath=str(blend), load_ui=False)
    bpy.context.scene.render.resolution_percentage = percentage
    depsgraph = bpy.context.evaluated_depsgraph_get()
    return addon.engine.sync.sync_scene(depsgraph)


def trace_and_replay(addon, scene, settings, repeat: int) -> dict:
    """Best of ``repeat`` tracer renders and best of ``repeat`` replays of its Embree calls."""
    renderer_mod = importlib.import_module(addon.__name__ + ".engine.tracer.renderer")
    settings.threads = 1
    traced, calls = [], []

    def record(query, embree_scene, origins, directions, tfar):
        calls.append((query, embree_scene, origins, directions, tfar))  # converted after timing

    for run in range(repeat):
        renderer = renderer_mod.Renderer(scene, settings)
        renderer.accel.recorder = record if run == 0 else None
        start = time.perf_counter()
        for _ in renderer.render_tiles():
            pass
        traced.append(time.perf_counter() - start)
    calls = [
        (
            q,
            sc,
            np.ascontiguousarray(o, np.float32),
            np.ascontiguousarray(d, np.float32),
            np.array(t, np.float32),
        )
        for q, sc, o, d, t in calls
    ]
    replays = []
    for _ in range(repeat):
        start = time.perf_counter()
        for query, embree_scene, origins, directions, tfar in calls:
            if query == "OCCLUDED":
                embree_scene.run(origins, directions, dists=tfar.copy(), query="OCCLUDED")
            else:
                embree_scene.run(origins, directions, dists=tfar.copy(), output=1)
        replays.append(time.perf_counter() - start)
    return {
        "rays": renderer.stats.rays,
        "tracer_s": min(traced),
        "embree_s": min(replays),
        "embree_rays": sum(len(c[2]) for c in calls),
    }


def peak_memory_mb(addon, scene, settings, tile: int) -> float:
    renderer_mod = importlib.import_module(addon.__name__ + ".engine.tracer.renderer")
    settings.threads = 1
    settings.tile_size = tile
    renderer = renderer_mod.Renderer(scene, settings)
    tracemalloc.start()
    tracemalloc.reset_peak()
    for _ in renderer.render_tiles():
        pass
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak / 2**20


def scene_arguments(description: str) -> argparse.Namespace:
    """The benchmarks' common options: resolution percentage, scenes, repeats."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--percentage", type=int, default=50, help="resolution percentage")
    parser.add_argument("--scenes", nargs="*", help="scene names (default: all bundled)")
    parser.add_argument("--repeat", type=int, default=3, help="runs of each, the best counts")
    return parser.parse_args()


def main() -> None:
    args = scene_arguments(__doc__.splitlines()[0])
    addon = load_addon()
    blends = bundled_blends(args.scenes)
    print(
        f"{'scene':<18} {'size':>9} {'camera':>8} {'shadow':>8} {'refl':>8} {'refr':>8} "
        f"{'tracer s':>9} {'embree s':>9} {'ratio':>6} {'Mrays/s':>8}"
    )
    ratios = []
    for blend in blends:
        scene, settings = tracer_scene(addon, blend, args.percentage)
        row = trace_and_replay(addon, scene, settings, args.repeat)
        r = row["rays"]
        total = sum(r.values())
        ratio = row["tracer_s"] / max(row["embree_s"], 1e-9)
        ratios.append(ratio)
        print(
            f"{blend.stem:<18} {settings.width:>4}x{settings.height:<4} {r['camera']:>8} "
            f"{r['shadow']:>8} {r['reflection']:>8} {r['refraction']:>8} "
            f"{row['tracer_s']:>9.3f} {row['embree_s']:>9.3f} {ratio:>6.1f} "
            f"{total / row['tracer_s'] / 1e6:>8.2f}"
        )
    print(f"median ratio tracer/embree: {float(np.median(ratios)):.1f} (target <= 2)")
    print("\npeak traced memory (MB) by tile size and image size, whitted_1980:")
    blend = ROOT / "sample_blends" / "whitted_1980.blend"
    for tile in (32, 64, 128):
        peaks = []
        for percentage in (50, 100, 200, 400):
            scene, settings = tracer_scene(addon, blend, percentage)
            peaks.append(
                (settings.width, settings.height, peak_memory_mb(addon, scene, settings, tile))
            )
        cells = "  ".join(f"{w}x{h}: {mb:7.1f}" for w, h, mb in peaks)
        print(f"tile {tile:>3}: {cells}   largest/smallest {peaks[-1][2] / peaks[0][2]:.2f}")


if __name__ == "__main__":
    main()
