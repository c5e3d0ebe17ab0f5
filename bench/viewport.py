"""How soon the viewport's Rendered shading shows something, and how soon it is done.

For each bundled scene a viewport of ``--size`` pixels looks through the scene camera
(matrices from Blender's own ``calc_matrix_camera``), driven as ``view_update`` and
``view_draw`` drive it. Printed per scene: the sync (``view_update``), the first coarse
image, the first full-resolution pass (1 sample), the last pass (``--samples``), and,
as the baseline measured in the same run, a final render of the same size and samples
through the tracer (``Renderer.render_tiles``, threads, no adaptive sampling). The
ratio ``viewport / final`` is what refining pass by pass costs over rendering once.

Run: ./whitted bench viewport [--size W H] [--samples N] [--scenes NAME ...]
"""

from __future__ import annotations

import argparse
import importlib
import time
from dataclasses import replace

from tracer_vs_embree import bundled_blends, load_addon


def _poll(session, view, deadline_s: float = 600.0) -> dict[str, float]:
    """Seconds from the view's first draw to its first image, first pass and last pass."""
    start = time.perf_counter()
    marks: dict[str, float] = {}
    snapshot = session.draw(view)
    while time.perf_counter() - start < deadline_s:
        now = time.perf_counter() - start
        if snapshot is not None and snapshot.rgba is not None:
            marks.setdefault("first image", now)
            if snapshot.samples >= 1:
                marks.setdefault("first pass", now)
        if not session.refining:
            marks["done"] = now
            return marks
        time.sleep(0.002)
        snapshot = session.draw(view)
    raise RuntimeError("the viewport render did not finish")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, nargs=2, default=(960, 540), metavar=("W", "H"))
    parser.add_argument("--samples", type=int, default=16)
    parser.add_argument("--scenes", nargs="*")
    args = parser.parse_args()
    addon = load_addon()
    import bpy

    viewport = importlib.import_module(addon.__name__ + ".engine.viewport")
    renderer_mod = importlib.import_module(addon.__name__ + ".engine.tracer.renderer")
    width, height = args.size
    print(f"viewport {width}x{height}, {args.samples} samples, seconds")
    header = "scene", "sync", "first image", "first pass", "done", "final", "ratio"
    print("{:<18} {:>7} {:>12} {:>11} {:>8} {:>8} {:>6}".format(*header))
    for blend in bundled_blends(args.scenes):
        bpy.ops.wm.open_mainfile(filepath=str(blend), load_ui=False)
        scene = bpy.context.scene
        scene.whitted.viewport_samples = args.samples
        depsgraph = bpy.context.evaluated_depsgraph_get()
        camera = scene.camera.evaluated_get(depsgraph)
        projection = camera.calc_matrix_camera(depsgraph, x=width, y=height)
        view = viewport.View(
            viewport.flat_matrix(camera.matrix_world.normalized()),
            viewport.flat_matrix(projection),
            width,
            height,
            True,
        )
        session = viewport.ViewportSession()
        start = time.perf_counter()
        session.update(depsgraph, scene.camera)
        synced = time.perf_counter() - start
        marks = _poll(session, view)
        session.close()
        synced_scene = session.synced
        settings = view.sized(synced_scene.settings)
        traced = replace(synced_scene.scene, camera=view.camera(synced_scene.lens))
        start = time.perf_counter()
        for _ in renderer_mod.Renderer(traced, settings).render_tiles():
            pass
        final = time.perf_counter() - start
        print(
            f"{blend.stem:<18} {synced:7.3f} {marks['first image']:12.3f} "
            f"{marks['first pass']:11.3f} {marks['done']:8.3f} {final:8.3f} "
            f"{marks['done'] / final:6.2f}"
        )


if __name__ == "__main__":
    main()
