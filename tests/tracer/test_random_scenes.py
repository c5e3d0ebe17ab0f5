"""Property-based: random, partly broken scenes never put NaN or Inf into any output buffer.

Scenes mix sane and degenerate input: collinear and repeated-index triangles,
NaN/Inf vertices, zero, negative and NaN radii, out-of-range material indices,
zero-length corner normals, shininess up to 1e12, index-matched and ior < 1
glass, and lights placed exactly on a vertex, on a sphere's surface, at the
camera, with zero size or zero power.
"""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scenes import look_at, pointing, render
from scenes import settings as render_settings

from engine.tracer.scene import (
    AreaShape,
    Camera,
    Light,
    LightType,
    Materials,
    Mesh,
    Projection,
    Scene,
    Spheres,
    World,
)

coord = st.floats(-3.0, 3.0, allow_nan=False, allow_infinity=False)
weird = st.sampled_from([np.nan, np.inf, -np.inf])
unit = st.floats(0.0, 1.0)
colour = st.tuples(unit, unit, unit)


@st.composite
def meshes(draw, n_materials):
    n_vert = draw(st.integers(3, 8))
    verts = np.array([[draw(coord) for _ in range(3)] for _ in range(n_vert)])
    for _ in range(draw(st.integers(0, 2))):  # poison a few vertices
        verts[draw(st.integers(0, n_vert - 1)), draw(st.integers(0, 2))] = draw(weird)
    n_tri = draw(st.integers(1, 6))
    tris = [[draw(st.integers(0, n_vert - 1)) for _ in range(3)] for _ in range(n_tri)]
    if draw(st.booleans()):  # a collinear triangle
        a, b = verts[0], verts[1]
        with np.errstate(invalid="ignore"):
            verts = np.vstack([verts, 0.5 * (a + b)])
        tris.append([0, 1, n_vert])
    tris = np.array(tris, np.int32)
    mats = np.array([draw(st.integers(-1, n_materials)) for _ in tris], np.int32)
    normals = None
    if draw(st.booleans()):
        normals = np.array(
            [[[draw(coord) for _ in range(3)] for _ in range(3)] for _ in tris], np.float64
        )
        normals[0, 0] = 0.0  # a zero-length corner normal
    return Mesh(verts, tris, mats, normals)


@st.composite
def material_tables(draw):
    n = draw(st.integers(1, 3))
    rows = []
    for _ in range(n):
        rows.append(
            {
                "ka": draw(colour),
                "kd": draw(colour),
                "ks": draw(colour),
                "shininess": draw(st.sampled_from([0.0, 1.0, 50.0, 1e6, 1e9, 1e12])),
                "mirror": draw(colour),
                "alpha": draw(st.sampled_from([0.0, 0.3, 1.0])),
                "ior": draw(st.sampled_from([1.0, 0.75, 1.33, 1.5, 2.4])),
                "fresnel": draw(st.integers(0, 2)),
                "emission": draw(st.sampled_from([(0, 0, 0), (1, 2, 3)])),
            }
        )
    return Materials.from_rows(rows)


@st.composite
def random_scenes(draw):
    mats = draw(material_tables())
    mesh_list = draw(st.lists(meshes(len(mats)), min_size=0, max_size=2))
    n_sph = draw(st.integers(0, 3))
    centers = np.array([[draw(coord) for _ in range(3)] for _ in range(n_sph)]).reshape(-1, 3)
    radii = np.array(
        [draw(st.sampled_from([0.0, -1.0, 1e-6, 0.5, 1.0, np.nan])) for _ in range(n_sph)]
    )
    sph_mats = np.array([draw(st.integers(-1, len(mats))) for _ in range(n_sph)], np.int32)
    # Candidate light positions: on a vertex, on a sphere's surface, at the camera, anywhere.
    eye = np.array([draw(coord), draw(coord), draw(st.floats(2.0, 6.0))])
    spots = [eye, np.array([draw(coord) for _ in range(3)])]
    for mesh in mesh_list:
        finite = mesh.vertices[np.isfinite(mesh.vertices).all(axis=1)]
        spots += list(finite[:2])
    for c, r in zip(centers, radii, strict=True):
        if np.isfinite(r) and r > 0:
            spots.append(c + np.array([0.0, 0.0, r]))
    lights = []
    for _ in range(draw(st.integers(0, 3))):
        m = pointing(spots[draw(st.integers(0, len(spots) - 1))], (0.1, 0.2, -1.0))
        lights.append(
            Light(
                LightType(draw(st.integers(0, 3))),
                draw(colour),
                draw(st.sampled_from([0.0, 1.0, 1000.0])),
                m,
                radius_m=draw(st.sampled_from([0.0, 0.1])),
                angle_rad=draw(st.sampled_from([0.0, 0.05, 3.0])),
                spot_size_rad=draw(st.sampled_from([0.0, 0.5, np.pi])),
                spot_blend=draw(st.sampled_from([0.0, 0.15, 1.0])),
                shape=AreaShape(draw(st.integers(0, 3))),
                size_x_m=draw(st.sampled_from([0.0, 0.5, 2.0])),
                size_y_m=draw(st.sampled_from([0.0, 0.3])),
            )
        )
    cam = Camera(
        look_at(eye, (0.0, 0.0, 0.0)),
        projection=Projection(draw(st.integers(0, 1))),
        ortho_scale=4.0,
    )
    world = World(background=draw(colour), ambient=draw(colour))
    return Scene(cam, mats, mesh_list, Spheres(centers, radii, sph_mats), lights, world)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_scenes(), st.integers(1, 2))
def test_random_scenes_never_produce_nan_or_inf(scene, samples):
    st_ = render_settings(6, 5, samples=samples, shadow_samples=2, max_depth=3)
    img, r = render(scene, st_)
    assert np.isfinite(img.rgba).all()
    assert np.isfinite(img.depth).all()
    assert np.isfinite(img.normal).all()
    assert (img.rgba[..., 3] >= 0).all() and (img.rgba[..., 3] <= 1).all()
    assert all(v >= 0 for v in r.stats.rays.values())
