"""What render passes cost: trace time with each group of passes against none, same run.

For each bundled scene the tracer renders single-threaded with no extra passes, with the
data passes (mist, position, object and material index), the light passes (diffuse,
glossy and transmission direct, indirect and colour, emission, environment), Cryptomatte
(object, material, asset at 6 levels) and all of them, each the best of ``--repeat`` runs.
It prints the times, their ratios to the render without passes, and checks that every
variant casts the same rays (passes read hits; they cast none).

Run: ./whitted bench pass_cost [--percentage P] [--repeat N] [--scenes NAME ...]
"""

from __future__ import annotations

import dataclasses
import importlib
import time

from tracer_vs_embree import bundled_blends, load_addon, scene_arguments, tracer_scene

GROUPS = {
    "none": (),
    "data": ("mist", "position", "object_index", "material_index"),
    "light": tuple(
        f"{lobe}_{part}"
        for lobe in ("diffuse", "glossy", "transmission")
        for part in ("direct", "indirect", "color")
    )
    + ("emission", "environment"),
    "crypto": ("crypto_object", "crypto_material", "crypto_asset"),
}
GROUPS["all"] = tuple(name for group in GROUPS.values() for name in group)


def best_time(renderer_mod, scene, settings, repeat: int) -> tuple[float, dict]:
    best, rays = float("inf"), {}
    for _ in range(repeat):
        renderer = renderer_mod.Renderer(scene, settings)
        start = time.perf_counter()
        for _ in renderer.render_tiles():
            pass
        best = min(best, time.perf_counter() - start)
        rays = dict(renderer.stats.rays)
    return best, rays


def main() -> None:
    args = scene_arguments(__doc__.splitlines()[0])
    addon = load_addon()
    renderer_mod = importlib.import_module(addon.__name__ + ".engine.tracer.renderer")
    print(f"{'scene':<18} " + " ".join(f"{g + ' s':>9} {'x':>5}" for g in GROUPS) + "  rays")
    for blend in bundled_blends(args.scenes):
        scene, settings = tracer_scene(addon, blend, args.percentage)
        settings = dataclasses.replace(settings, threads=1)
        cells, ray_counts = [], []
        base = None
        for names in GROUPS.values():
            seconds, rays = best_time(
                renderer_mod, scene, dataclasses.replace(settings, passes=names), args.repeat
            )
            base = seconds if base is None else base
            cells.append(f"{seconds:>9.3f} {seconds / base:>5.2f}")
            ray_counts.append(rays)
        same = "same" if all(r == ray_counts[0] for r in ray_counts) else "DIFFER"
        print(f"{blend.stem:<18} " + " ".join(cells) + f"  {same}")


if __name__ == "__main__":
    main()
