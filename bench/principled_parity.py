"""Whitted vs Cycles for Principled BSDF materials (direct light only): lit-pixel errors.

    .venv/bin/python bench/principled_parity.py [--quick] [--json out.json]

For each material (base colour, roughness, Specular IOR Level, metallic) it renders a plane
and a sphere under a point light and under a uniform world (radiance 1), with both engines
(Cycles: CPU, max_bounces 0, box filter, Standard view, EXR), and prints the mean relative
error over lit pixels, the relative error of the summed highlight region (pixels where a
black-base twin of the material is above 10% of its peak) and over the rest.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
import blender_support as bs

SIZE = 48


def build(geometry: str, lighting: str, inputs: dict):
    import bpy

    scene = bs.new_scene(size=(SIZE, SIZE))
    if geometry == "plane":
        bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=6.0)
        bs.add_mesh(scene, "plane", bs.principled("m", **inputs), size=40)
    else:
        bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=2.4)
        bs.add_mesh(
            scene, "uv_sphere", bs.principled("m", **inputs), radius=1.0, segments=64, ring_count=32
        )
        bpy.ops.object.shade_smooth()
    if lighting == "point":
        location = (0.5, 0.3, 2.0) if geometry == "plane" else (1.5, 1.0, 3.0)
        bs.add_light(scene, "POINT", location, energy=100.0, shadow_soft_size=0.0)
    else:
        background = scene.world.node_tree.nodes["Background"]
        background.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
        background.inputs["Strength"].default_value = 1.0
        scene.render.film_transparent = True
    scene.whitted.samples, scene.whitted.shadow_samples = 4, 1
    bs.use_box_filter(scene)
    return scene


def render_pair(geometry, lighting, inputs, tmp: Path, samples: int):
    scene = build(geometry, lighting, inputs)
    whitted = bs.render(scene, tmp / "w.exr")["rgba"][..., :3]
    bs.use_cycles(scene, samples)
    cycles = bs.render(scene, tmp / "c.exr")["rgba"][..., :3]
    return whitted, cycles


def cycles_only(geometry, lighting, inputs, tmp: Path, samples: int):
    scene = build(geometry, lighting, inputs)
    bs.use_cycles(scene, samples)
    return bs.render(scene, tmp / "c.exr")["rgba"][..., :3]


def materials(quick: bool):
    colours = (0.5,) if quick else (0.5, 0.8)
    for c, r, level in itertools.product(colours, (0.2, 0.5, 1.0), (0.0, 0.5, 1.0)):
        yield {"base": c, "roughness": r, "level": level, "metallic": 0.0}
    for c, r in itertools.product(colours, (0.2, 0.5, 1.0)):
        yield {"base": c, "roughness": r, "level": 0.5, "metallic": 1.0}


def inputs_of(m: dict, base=None) -> dict:
    c = m["base"] if base is None else base
    return {
        "Base_Color": (c, c, c, 1.0),
        "Roughness": m["roughness"],
        "Specular_IOR_Level": m["level"],
        "Metallic": m["metallic"],
    }


def measure(m, geometry, lighting, tmp, samples):
    w, c = render_pair(geometry, lighting, inputs_of(m), tmp, samples)
    lum_w, lum_c = w.mean(axis=2), c.mean(axis=2)
    lit = lum_c > 1e-3 * lum_c.max()
    lit &= ~bs.edge_pixels(lit)
    result = {
        "lit": float((np.abs(lum_w - lum_c)[lit] / lum_c[lit]).mean()),
        "bias": float(lum_w[lit].sum() / lum_c[lit].sum() - 1.0),
    }
    if lighting == "point" and (m["level"] > 0 or m["metallic"] > 0):
        spec = cycles_only(
            geometry, lighting, inputs_of(m, base=0.0 if not m["metallic"] else None), tmp, samples
        )
        spec = spec.mean(axis=2)
        high = lit & (spec > 0.1 * spec.max())
        rest = lit & ~high
        result["high"] = float(lum_w[high].sum() / lum_c[high].sum() - 1.0)
        result["high_px"] = int(high.sum())
        if rest.sum() > 10:
            result["rest"] = float((np.abs(lum_w - lum_c)[rest] / lum_c[rest]).mean())
    return result


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--samples", type=int, default=256)
    parser.add_argument("--json")
    args = parser.parse_args()
    bs.load_addon()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for m in materials(args.quick):
            for geometry, lighting in itertools.product(("plane", "sphere"), ("point", "world")):
                r = measure(m, geometry, lighting, Path(tmp), args.samples)
                rows.append({**m, "geometry": geometry, "lighting": lighting, **r})
                fmt = "  ".join(
                    f"{k}={v:+.3f}" if isinstance(v, float) else f"{k}={v}" for k, v in r.items()
                )
                print(
                    f"c={m['base']} r={m['roughness']} spec={m['level']} "
                    f"metal={m['metallic']:.0f} {geometry:6s} {lighting:5s} {fmt}",
                    flush=True,
                )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
