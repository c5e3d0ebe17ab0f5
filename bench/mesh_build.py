"""What a heavy mesh costs before the first ray: baking and Embree build against raw Embree.

A smooth height field of about N triangles (corner normals, one material, seen whole) is baked
(validation, placement relative to the camera, float32 corners, corner normals) and its
Embree scenes built by the tracer; the same float32 triangles are then committed to a raw
embreex scene in the same run, best of ``--repeat``, as corners (k, 3, 3) and as shared
vertices with indices (how the tracer gives them: embreex copies either element by
element, and shared vertices once). Prints seconds per stage, the tracer's build (bake +
Embree) over raw indexed Embree, and the first tile's trace for scale.

Run: ./whitted bench mesh_build [--repeat N] [--sizes TRIANGLES ...]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from engine.tracer.accel import _embreex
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


def wavy_grid(triangles: int) -> Mesh:
    """A 2 m square height field z = 0.1 sin(3x) cos(3y) of about ``triangles`` triangles
    (none degenerate, so every one is kept) with its exact normals at the corners."""
    cells = max(2, int(np.sqrt(triangles / 2.0)))
    xs = np.linspace(-1.0, 1.0, cells + 1)
    x, y = (a.ravel() for a in np.meshgrid(xs, xs, indexing="ij"))
    z = 0.1 * np.sin(3.0 * x) * np.cos(3.0 * y)
    verts = np.stack([x, y, z], axis=1)
    slope_x = 0.3 * np.cos(3.0 * x) * np.cos(3.0 * y)
    slope_y = -0.3 * np.sin(3.0 * x) * np.sin(3.0 * y)
    normals = np.stack([-slope_x, -slope_y, np.ones_like(x)], axis=1)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    index = np.arange(verts.shape[0]).reshape(cells + 1, cells + 1)
    a, b = index[:-1, :-1].ravel(), index[1:, :-1].ravel()
    c, d = index[1:, 1:].ravel(), index[:-1, 1:].ravel()
    tris = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)]).astype(np.int32)
    return Mesh(
        verts,
        tris,
        np.zeros(tris.shape[0], np.int32),
        corner_normals=normals[tris],
        name="wavy grid",
    )


def scene_of(mesh: Mesh) -> Scene:
    camera = np.eye(4)
    camera[:3, 3] = (0.0, 0.0, 4.0)
    grey = Materials(
        ka=np.full((1, 3), 0.8),
        kd=np.full((1, 3), 0.8),
        ks=np.zeros((1, 3)),
        shininess=np.ones(1),
        mirror=np.zeros((1, 3)),
        alpha=np.ones(1),
        ior=np.ones(1),
        fresnel=np.zeros(1, np.int8),
        emission=np.zeros((1, 3)),
    )
    sun = Light(LightType.SUN, (1.0, 1.0, 1.0), 3.0, np.eye(4))
    return Scene(Camera(camera), grey, [mesh], Spheres.empty(), [sun])


def raw_embree(vertices32: np.ndarray, indices: np.ndarray | None = None) -> float:
    """Seconds to commit ``vertices32`` (m, 3, 3) corners, or (p, 3) points with their
    ``indices`` (m, 3), to a robust embreex scene."""
    rtcore_scene, mesh_construction, device = _embreex()
    start = time.perf_counter()
    scene = rtcore_scene.EmbreeScene(device, robust=True)
    if indices is None:
        mesh_construction.TriangleMesh(scene, vertices32)
    else:
        mesh_construction.TriangleMesh(scene, vertices32, indices)
    scene.run(np.zeros((1, 3), np.float32), np.ones((1, 3), np.float32), dists=0.0)
    return time.perf_counter() - start


def measure(triangles: int, repeat: int) -> dict:
    sc = scene_of(wavy_grid(triangles))
    settings = RenderSettings(width=160, height=120, samples=1, threads=1)
    bakes, builds, traces, embree, indexed = [], [], [], [], []
    for _ in range(repeat):
        start = time.perf_counter()
        renderer = Renderer(sc, settings)
        baked = time.perf_counter()
        moment = renderer.moments[0]
        moment.integrator  # noqa: B018 - builds the Embree scenes
        built = time.perf_counter()
        for _ in renderer.render_tiles():
            pass
        traced = time.perf_counter()
        bakes.append(baked - start)
        builds.append(built - baked)
        traces.append(traced - built)
        triangles = moment.geometry.triangles
        embree.append(raw_embree(np.ascontiguousarray(triangles.vertices32)))
        points = np.ascontiguousarray(triangles.points32)
        indexed.append(raw_embree(points, np.ascontiguousarray(triangles.corner_index)))
    return {
        "triangles": len(moment.geometry.triangles),
        "bake": min(bakes),
        "build": min(builds),
        "trace": min(traces),
        "embree": min(embree),
        "indexed": min(indexed),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs of each, the best counts")
    parser.add_argument(
        "--sizes", type=int, nargs="*", default=[10_000, 100_000, 1_000_000], help="triangles"
    )
    args = parser.parse_args()
    print(
        f"{'triangles':>10} {'bake s':>8} {'embree build s':>15} {'raw corners s':>14} "
        f"{'raw indexed s':>14} {'(bake+build)/raw indexed':>25} {'us/triangle':>12} "
        f"{'trace s':>8}"
    )
    for size in args.sizes:
        row = measure(size, args.repeat)
        whole = row["bake"] + row["build"]
        print(
            f"{row['triangles']:>10} {row['bake']:>8.3f} {row['build']:>15.3f} "
            f"{row['embree']:>14.3f} {row['indexed']:>14.3f} {whole / row['indexed']:>25.1f} "
            f"{whole / row['triangles'] * 1e6:>12.2f} {row['trace']:>8.3f}"
        )


if __name__ == "__main__":
    main()
