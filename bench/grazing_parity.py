"""Principled planes seen from head on to grazing angles, Whitted against Cycles.

Two tables. Under a white world of radiance 1 (orthographic 16x12 view of a large plane,
box filter, Cycles ``--cycles-samples``): the mean of the image per view angle, Whitted /
Cycles, for smooth and rough plastics and metals. Under a point light at the camera's
mirror position (perspective 48x32): the whole highlight, Whitted over Cycles.

Run: ./whitted bench grazing_parity [--cycles-samples N]
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

import blender_support as bs

ANGLES = (0, 60, 70, 80, 85)
WORLD_CASES = {
    "black plastic r 0": {"Base_Color": (0, 0, 0, 1), "Roughness": 0.0},
    "grey 0.8 plastic r 0": {"Base_Color": (0.8, 0.8, 0.8, 1), "Roughness": 0.0},
    "black plastic r 0.3": {"Base_Color": (0, 0, 0, 1), "Roughness": 0.3},
    "black plastic r 0.6": {"Base_Color": (0, 0, 0, 1), "Roughness": 0.6},
    "black plastic r 1": {"Base_Color": (0, 0, 0, 1), "Roughness": 1.0},
    "metal 0.5 r 0": {"Base_Color": (0.5, 0.5, 0.5, 1), "Roughness": 0.0, "Metallic": 1.0},
    "metal 0.5 r 0.4": {"Base_Color": (0.5, 0.5, 0.5, 1), "Roughness": 0.4, "Metallic": 1.0},
    "metal 0.5 r 1": {"Base_Color": (0.5, 0.5, 0.5, 1), "Roughness": 1.0, "Metallic": 1.0},
}
# (base colour, metallic, roughness, view angle, light)
HIGHLIGHT_CASES = (
    (0.0, 0.0, 0.3, 0, "POINT"),
    (0.0, 0.0, 0.3, 45, "POINT"),
    (0.0, 0.0, 0.3, 70, "POINT"),
    (0.0, 0.0, 0.5, 0, "POINT"),
    (0.0, 0.0, 0.5, 70, "POINT"),
    (0.0, 0.0, 0.5, 80, "SUN"),
    (0.8, 1.0, 1.0, 0, "POINT"),
    (0.8, 1.0, 1.0, 70, "POINT"),
    (0.8, 1.0, 0.3, 70, "POINT"),
    (0.8, 1.0, 0.7, 80, "SUN"),
)


def _render(scene, engine: str, samples: int, out: Path) -> np.ndarray:
    scene.render.engine = engine
    if engine == "CYCLES":
        bs.use_cycles(scene, samples)
    return bs.render(scene, out / f"{engine}.exr")["rgba"][..., :3].astype(np.float64)


def world_lit(inputs: dict, angle: float, engine: str, samples: int, out: Path) -> float:
    scene = bs.new_scene(engine, (16, 12))
    bs.use_box_filter(scene)
    background = scene.world.node_tree.nodes["Background"]
    background.inputs["Color"].default_value = (1, 1, 1, 1)
    background.inputs["Strength"].default_value = 1.0
    a = math.radians(angle)
    eye = (-6 * math.sin(a), 0, 6 * math.cos(a))
    bs.look_at(bs.add_camera(scene, location=eye, type="ORTHO", ortho_scale=1.0))
    bs.add_mesh(scene, "plane", bs.principled("m", **inputs), size=60.0)
    return float(_render(scene, engine, samples, out).mean())


def highlight(case: tuple, engine: str, samples: int, out: Path) -> float:
    base, metallic, roughness, angle, light = case
    scene = bs.new_scene(engine, (48, 32))
    bs.use_box_filter(scene)
    a = math.radians(angle)
    bs.look_at(bs.add_camera(scene, location=(-6 * math.sin(a), 0, 6 * math.cos(a))))
    inputs = {"Base_Color": (base, base, base, 1), "Roughness": roughness, "Metallic": metallic}
    bs.add_mesh(scene, "plane", bs.principled("m", **inputs), size=30.0)
    if light == "SUN":
        sun = bs.add_light(scene, "SUN", (0, 0, 5), energy=3.0)
        sun.rotation_euler = (0.0, a, 0.0)
    else:
        bs.add_light(scene, "POINT", (6 * math.sin(a), 0, 6 * math.cos(a)), energy=1000.0)
    return float(_render(scene, engine, samples, out).sum())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles-samples", type=int, default=128)
    args = parser.parse_args()
    bs.load_addon()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        print("white world, mean of the image, Whitted / Cycles")
        print(f"{'material':<22}" + "".join(f"{a:>16}" for a in ANGLES))
        for name, inputs in WORLD_CASES.items():
            cells = []
            for angle in ANGLES:
                w = world_lit(inputs, angle, "WHITTED", args.cycles_samples, out)
                c = world_lit(inputs, angle, "CYCLES", args.cycles_samples, out)
                cells.append(f"{w:.3f} / {c:.3f}")
            print(f"{name:<22}" + "".join(f"{cell:>16}" for cell in cells), flush=True)
        print("\nhighlight at the mirror position, sum Whitted / sum Cycles")
        for case in HIGHLIGHT_CASES:
            w = highlight(case, "WHITTED", args.cycles_samples, out)
            c = highlight(case, "CYCLES", args.cycles_samples, out)
            base, metallic, roughness, angle, light = case
            kind = "metal" if metallic else "plastic"
            print(f"{kind} {base} r {roughness} view {angle} {light}: {w / c:.2f}", flush=True)


if __name__ == "__main__":
    main()
