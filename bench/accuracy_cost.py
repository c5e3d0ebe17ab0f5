"""What accuracy costs in time: error against a converged render for each quality knob.

For each scene one knob at a time is swept from the engine's defaults (anti-aliasing
samples, shadow samples, maximum depth, minimum contribution, and the adaptive
threshold at 16 samples; adaptive anti-aliasing is off for the other sweeps). Scenes
with motion blur also sweep the shutter instants at 64 samples against 64 instants
(their time includes syncing the scene at each instant), and scenes whose world sends
ambient light sweep the ambient occlusion rays per hit (0: the classic unoccluded term)
against 256, and scenes with hair sweep its tubes' sides against 16 and their most pieces
per interval against 8 (their time includes syncing the scene, where the tubes are made).
Every
render is timed (wall clock, one worker thread per core unless ``--threads`` says
otherwise, building the scene's BVH included) and compared
with a high-quality reference of the same scene by the RMSE of linear RGB clipped to
[0, 1], i.e. what a display shows: a sub-pixel highlight far above 1 would otherwise
dominate. Prints a table per scene and writes an SVG plot of error against time per
knob to ``bench/out/accuracy_cost_<scene>.svg``.

Run: ./whitted bench accuracy_cost [--percentage P] [--threads N] [--scenes NAME ...]
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import time

import numpy as np
from tracer_vs_embree import ROOT, load_addon, tracer_scene

OUT = ROOT / "bench" / "out"
KNOBS = {
    "samples": [1, 2, 4, 8, 16],
    "shadow_samples": [1, 4, 16, 64],
    "max_depth": [0, 1, 2, 4, 8],
    "min_contribution": [1e-1, 1e-2, 1e-3, 1e-4],
    "adaptive_threshold": [0.1, 0.03, 0.01, 0.003, 0.0],
}
KNOB_BASE = {"adaptive_threshold": {"samples": 16}}  # adaptive needs more than 4 samples
REFERENCE = {
    "samples": 32,
    "shadow_samples": 64,
    "max_depth": 12,
    "min_contribution": 0.0,
    "adaptive_threshold": 0.0,
}
COLORS = {
    "adaptive_threshold": "#ff7f0e",
    "samples": "#1f77b4",
    "shadow_samples": "#d62728",
    "max_depth": "#2ca02c",
    "min_contribution": "#9467bd",
    "shutter_instants": "#8c564b",
    "ambient_occlusion_samples": "#17becf",
    "hair_sides": "#e377c2",
    "hair_subdivisions": "#7f7f7f",
}
INSTANTS = [1, 2, 4, 8, 16, 32]
INSTANTS_REFERENCE = 64
INSTANTS_SAMPLES = 64  # every pixel sees each of up to 64 instants once
OCCLUSION = [0, 1, 2, 4, 16, 64]
OCCLUSION_REFERENCE = 256
HAIR_KNOBS = {"hair_sides": ([3, 4, 5, 7, 9], 16), "hair_subdivisions": ([1, 2, 4], 8)}


def render(renderer_mod, scene, settings) -> tuple[np.ndarray, float, int]:
    start = time.perf_counter()
    renderer = renderer_mod.Renderer(scene, settings)
    image = renderer.render_image()
    displayed = np.clip(image.rgba[..., :3].astype(np.float64), 0.0, 1.0)
    return displayed, time.perf_counter() - start, renderer.stats.total_rays


def sweep(renderer_mod, scene, base) -> list[dict]:
    base = dataclasses.replace(base, adaptive_threshold=0.0)
    reference, ref_s, ref_rays = render(renderer_mod, scene, dataclasses.replace(base, **REFERENCE))
    rows = [{"knob": "reference", "value": "", "seconds": ref_s, "rays": ref_rays, "rmse": 0.0}]
    for knob, values in KNOBS.items():
        for value in values:
            settings = dataclasses.replace(base, **KNOB_BASE.get(knob, {}), **{knob: value})
            image, seconds, rays = render(renderer_mod, scene, settings)
            rmse = float(np.sqrt(np.mean((image - reference) ** 2)))
            rows.append(
                {"knob": knob, "value": value, "seconds": seconds, "rays": rays, "rmse": rmse}
            )
    return rows


def occlusion_sweep(renderer_mod, scene, base) -> list[dict]:
    """Rows for the ambient occlusion rays per hit, against ``OCCLUSION_REFERENCE`` rays
    (none when the scene's plan casts no such rays: nothing to occlude, no ambient light)."""
    base = dataclasses.replace(base, adaptive_threshold=0.0)
    settings = dataclasses.replace(base, ambient_occlusion_samples=OCCLUSION_REFERENCE)
    if not renderer_mod.Renderer(scene, settings).plan.ambient_occlusion:
        return []
    reference, _, _ = render(renderer_mod, scene, settings)
    rows = []
    for count in OCCLUSION:
        settings = dataclasses.replace(base, ambient_occlusion_samples=count)
        image, seconds, rays = render(renderer_mod, scene, settings)
        rmse = float(np.sqrt(np.mean((image - reference) ** 2)))
        rows.append(
            {
                "knob": "ambient_occlusion_samples",
                "value": count,
                "seconds": seconds,
                "rays": rays,
                "rmse": rmse,
            }
        )
    return rows


def has_hair(scene) -> bool:
    """Whether the Blender scene has a Curves object or a hair particle system."""
    return any(
        obj.type == "CURVES"
        or any(system.settings.type == "HAIR" for system in getattr(obj, "particle_systems", ()))
        for obj in scene.objects
    )


def hair_sweep(addon, renderer_mod, base) -> list[dict]:
    """Rows for the hair tubes' sides and most pieces per interval (Render Properties >
    Curves), each against its reference with the other at the file's setting; the seconds
    include the sync that makes the tubes."""
    import bpy

    sync = importlib.import_module(addon.__name__ + ".engine.sync")
    whitted = bpy.context.scene.whitted
    if not has_hair(bpy.context.scene):
        return []
    base = dataclasses.replace(base, adaptive_threshold=0.0)

    def rendered(knob: str, value: int) -> tuple[np.ndarray, float, int]:
        kept = getattr(whitted, knob)
        setattr(whitted, knob, value)
        start = time.perf_counter()
        scene, _ = sync.sync_scene(bpy.context.evaluated_depsgraph_get())
        sync_s = time.perf_counter() - start
        setattr(whitted, knob, kept)
        image, seconds, rays = render(renderer_mod, scene, base)
        return image, sync_s + seconds, rays

    rows = []
    for knob, (values, reference_value) in HAIR_KNOBS.items():
        reference, _, _ = rendered(knob, reference_value)
        for value in values:
            image, seconds, rays = rendered(knob, value)
            rmse = float(np.sqrt(np.mean((image - reference) ** 2)))
            rows.append(
                {"knob": knob, "value": value, "seconds": seconds, "rays": rays, "rmse": rmse}
            )
    return rows


def shutter_scenes(addon, count: int) -> tuple[list, float]:
    """The open file's scene at ``count`` instants of its shutter (one when nothing moves),
    and the seconds the syncs took."""
    import bpy

    sync = importlib.import_module(addon.__name__ + ".engine.sync")
    scene = bpy.context.scene
    start = time.perf_counter()
    scenes, _ = sync.sync_render(
        bpy.context.evaluated_depsgraph_get(),
        lambda whole, sub: scene.frame_set(whole, subframe=sub),
        instants=count,
    )
    return scenes, time.perf_counter() - start


def shutter_sweep(addon, renderer_mod, base) -> list[dict]:
    """Rows for the shutter instants knob, against ``INSTANTS_REFERENCE`` instants."""
    base = dataclasses.replace(base, adaptive_threshold=0.0, samples=INSTANTS_SAMPLES)
    scenes, _ = shutter_scenes(addon, INSTANTS_REFERENCE)
    reference, _, _ = render(renderer_mod, scenes, base)
    rows = []
    for count in INSTANTS:
        scenes, sync_s = shutter_scenes(addon, count)
        image, seconds, rays = render(renderer_mod, scenes, base)
        rmse = float(np.sqrt(np.mean((image - reference) ** 2)))
        rows.append(
            {
                "knob": "shutter_instants",
                "value": count,
                "seconds": sync_s + seconds,
                "rays": rays,
                "rmse": rmse,
            }
        )
    return rows


def svg_plot(rows: list[dict], title: str) -> str:
    """Log-log plot of RMSE against seconds, one polyline per knob (no plotting library)."""
    pts = [r for r in rows if r["knob"] != "reference"]
    floor = min((r["rmse"] for r in pts if r["rmse"] > 0), default=1e-6) / 2
    xs = np.log10([r["seconds"] for r in pts])
    ys = np.log10([max(r["rmse"], floor) for r in pts])
    x0, x1, y0, y1 = xs.min() - 0.1, xs.max() + 0.1, ys.min() - 0.1, ys.max() + 0.1
    width, height, pad = 640, 420, 60

    def px(x, y):
        return (
            pad + (x - x0) / (x1 - x0) * (width - 2 * pad),
            height - pad - (y - y0) / (y1 - y0) * (height - 2 * pad),
        )

    parts = [
        (
            f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
            f'font-family="sans-serif" font-size="12">'
        ),
        f'<rect width="{width}" height="{height}" fill="white"/>',
        f'<text x="{width / 2}" y="20" text-anchor="middle" font-size="14">{title}</text>',
        f'<text x="{width / 2}" y="{height - 15}" text-anchor="middle">render time (s, log)</text>',
        (
            f'<text x="15" y="{height / 2}" transform="rotate(-90 15 {height / 2})" '
            f'text-anchor="middle">RMSE vs reference (log)</text>'
        ),
        (
            f'<rect x="{pad}" y="{pad}" width="{width - 2 * pad}" height="{height - 2 * pad}" '
            f'fill="none" stroke="#888"/>'
        ),
    ]
    for decade in range(int(np.floor(x0)), int(np.ceil(x1)) + 1):
        for m in (1, 2, 5):
            x = decade + np.log10(m)
            if x0 <= x <= x1:
                a, _ = px(x, y0)
                parts.append(
                    f'<text x="{a:.1f}" y="{height - pad + 15}" text-anchor="middle">'
                    f"{10**x:g}</text>"
                )
    for decade in range(int(np.floor(y0)), int(np.ceil(y1)) + 1):
        if y0 <= decade <= y1:
            _, b = px(x0, decade)
            parts.append(f'<text x="{pad - 5}" y="{b + 4:.1f}" text-anchor="end">1e{decade}</text>')
    for i, (knob, color) in enumerate(COLORS.items()):
        sel = [(x, y, r["value"]) for x, y, r in zip(xs, ys, pts, strict=True) if r["knob"] == knob]
        line = " ".join(f"{px(x, y)[0]:.1f},{px(x, y)[1]:.1f}" for x, y, _ in sel)
        parts.append(f'<polyline points="{line}" fill="none" stroke="{color}" stroke-width="2"/>')
        for x, y, value in sel:
            a, b = px(x, y)
            parts.append(
                f'<circle cx="{a:.1f}" cy="{b:.1f}" r="3" fill="{color}"/>'
                f'<text x="{a + 5:.1f}" y="{b - 5:.1f}" fill="{color}">{value:g}</text>'
            )
        parts.append(
            f'<text x="{width - pad - 185}" y="{pad + 18 + 16 * i}" fill="{color}">{knob}</text>'
        )
    parts.append("</svg>")
    return "\n".join(parts)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--percentage", type=int, default=50, help="resolution percentage")
    parser.add_argument("--scenes", nargs="*", default=["whitted_1980", "cornell_box"])
    parser.add_argument("--threads", type=int, default=0, help="worker threads (0: one per core)")
    args = parser.parse_args()
    addon = load_addon()
    import bpy

    renderer_mod = importlib.import_module(addon.__name__ + ".engine.tracer.renderer")
    OUT.mkdir(parents=True, exist_ok=True)
    for name in args.scenes:
        scene, base = tracer_scene(addon, ROOT / "sample_blends" / f"{name}.blend", args.percentage)
        base = dataclasses.replace(base, threads=args.threads)
        rows = sweep(renderer_mod, scene, base) + occlusion_sweep(renderer_mod, scene, base)
        if bpy.context.scene.render.use_motion_blur:
            rows += shutter_sweep(addon, renderer_mod, base)
        rows += hair_sweep(addon, renderer_mod, base)
        print(
            f"\n{name} {base.width}x{base.height}; defaults: samples {base.samples}, shadow "
            f"samples {base.shadow_samples}, max depth {base.max_depth}, min contribution "
            f"{base.min_contribution:g}; threads {base.threads or 'one per core'}; reference: "
            f"{REFERENCE}"
        )
        if bpy.context.scene.render.use_motion_blur:
            print(
                f"shutter_instants at {INSTANTS_SAMPLES} samples against "
                f"{INSTANTS_REFERENCE} instants; seconds include syncing each instant"
            )
        if has_hair(bpy.context.scene):
            print(
                "hair knobs against "
                + ", ".join(f"{k} {ref}" for k, (_, ref) in HAIR_KNOBS.items())
                + "; seconds include the sync that makes the tubes"
            )
        print(f"{'knob':<26} {'value':>8} {'seconds':>8} {'rays':>10} {'RMSE':>10}")
        for r in rows:
            print(
                f"{r['knob']:<26} {r['value']!s:>8} {r['seconds']:>8.3f} {r['rays']:>10} "
                f"{r['rmse']:>10.5f}"
            )
        path = OUT / f"accuracy_cost_{name}.svg"
        path.write_text(svg_plot(rows, f"{name}: error against time, one knob at a time"))
        print(f"plot: {path.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
