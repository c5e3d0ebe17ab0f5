"""Render time against the number of analytic spheres, with and without Embree boxes.

A floor with N analytic spheres (particles rendered as exact spheres) and a point light,
160x120 at 4 samples, rendered with the tracer's bounding-box candidates (used from
``PROXY_MIN_SPHERES`` spheres on) and with every sphere tested against every ray, in the
same run; prints both times and their ratio.

Run: ./whitted bench many_spheres
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from engine.tracer import spheres as spheres_module
from engine.tracer.renderer import Renderer
from engine.tracer.scene import (
    Camera,
    Light,
    LightType,
    Materials,
    Mesh,
    Scene,
    Spheres,
)
from engine.tracer.settings import RenderSettings


def field_of_spheres(count: int) -> Scene:
    rng = np.random.default_rng(1)
    centers = rng.uniform(-4.0, 4.0, (count, 3))
    centers[:, 2] = np.abs(centers[:, 2]) + 0.5
    floor = Mesh(
        np.array([[-6, -6, 0], [6, -6, 0], [6, 6, 0], [-6, 6, 0]], np.float64),
        np.array([[0, 1, 2], [0, 2, 3]], np.int32),
        np.zeros(2, np.int32),
    )
    camera = np.eye(4)
    camera[:3, :3] = [[1, 0, 0], [0, 0.447, 0.894], [0, -0.894, 0.447]]  # looks down at 63 deg
    camera[:3, 3] = (0.0, -12.0, 6.0)
    light = np.eye(4)
    light[:3, 3] = (3.0, -3.0, 8.0)
    return Scene(
        Camera(camera, lens_mm=35.0),
        Materials.from_rows([{"kd": (0.8,) * 3}, {"kd": (0.2, 0.4, 0.8)}]),
        [floor],
        Spheres(centers, np.full(count, 0.3), np.ones(count, np.int32)),
        [Light(LightType.POINT, (1.0, 1.0, 1.0), 2000.0, light)],
    )


def seconds(scene: Scene) -> float:
    renderer = Renderer(scene, RenderSettings(width=160, height=120, samples=4))
    start = time.perf_counter()
    renderer.render_image()
    return time.perf_counter() - start


def main() -> None:
    threshold = spheres_module.PROXY_MIN_SPHERES
    print(f"{'spheres':>8} {'boxes s':>9} {'every sphere s':>15} {'ratio':>6}")
    for count in (20, 200, 2000):
        scene = field_of_spheres(count)
        boxed = seconds(scene)
        spheres_module.PROXY_MIN_SPHERES = 10**9
        looped = seconds(scene)
        spheres_module.PROXY_MIN_SPHERES = threshold
        print(f"{count:>8} {boxed:>9.3f} {looped:>15.3f} {looped / boxed:>6.1f}")


if __name__ == "__main__":
    main()
