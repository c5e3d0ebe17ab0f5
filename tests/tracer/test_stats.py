"""Ray counts per kind are exact: the tracer simulates only the effects a scene calls for."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import scenes
from scenes import (
    diffuse,
    grid_plane,
    materials,
    ortho_down,
    ortho_pixel_offsets,
    point_light,
    render,
    settings,
)

from engine.tracer.scene import AreaShape, FresnelMode

W, H = 16, 12


def plane_scene(lights, mat=None, **kw):
    return scenes.scene(
        ortho_down((0, 0), 5.0, 4.0),
        materials(mat or diffuse()),
        [grid_plane(-10, -10, 10, 10, cells=2)],
        lights=lights,
        **kw,
    )


@pytest.mark.parametrize("samples", [1, 3])
def test_diffuse_scene_casts_camera_rays_and_one_shadow_ray_per_lit_hit_only(samples):
    _, r = render(
        plane_scene([point_light((0.3, 0.2, 2.0), 100.0)]), settings(W, H, samples=samples)
    )
    assert r.stats.rays == {
        "camera": W * H * samples,
        "shadow": W * H * samples,  # every hit faces the light
        "reflection": 0,
        "refraction": 0,
    }
    assert not r.plan.reflection and not r.plan.refraction and r.plan.shadows


def test_each_hard_light_adds_one_shadow_ray_per_lit_hit():
    lights = [
        point_light((0.3, 0.2, 2.0), 100.0),
        scenes.sun_light((0.2, 0.1, -1.0), 2.0),
        point_light((0.0, 0.0, -1.0), 100.0),  # below the plane: lights no hit, casts no ray
    ]
    _, r = render(plane_scene(lights), settings(W, H))
    assert r.stats.rays["shadow"] == 2 * W * H


@pytest.mark.parametrize(
    "mat",
    [
        scenes.emissive((1.0, 0.5, 0.2)),
        diffuse((0.0, 0.0, 0.0)),
        diffuse((0.8, 0.8, 0.8), alpha=0.0, ior=1.0),
    ],
    ids=["emission_only", "black", "fully_transparent"],
)
def test_surfaces_that_reflect_no_direct_light_cast_no_shadow_rays(mat):
    _, r = render(plane_scene([point_light((0.3, 0.2, 2.0), 100.0)], mat), settings(W, H))
    assert r.stats.rays["shadow"] == 0


def test_spot_light_casts_shadow_rays_only_inside_its_cone():
    size, blend = np.radians(50.0), 0.3
    light = scenes.spot_light((0.2, 0.0, 1.5), (0, 0, -1), 100.0, size, blend)
    _, r = render(plane_scene([light]), settings(W, H))
    x, y = ortho_pixel_offsets(W, H, 4.0)
    to_p = np.stack([x - 0.2, y, np.full_like(x, -1.5)], -1)
    cos_a = -to_p[..., 2] / np.linalg.norm(to_p, axis=-1)
    inside = cos_a > np.cos(size / 2)
    assert 0 < inside.sum() < W * H
    assert r.stats.rays["shadow"] == inside.sum()


@pytest.mark.parametrize("shadow_samples", [1, 5])
def test_soft_lights_cast_shadow_samples_rays_per_lit_hit(shadow_samples):
    lights = [
        point_light((0.3, 0.2, 2.0), 100.0, radius_m=0.2),
        scenes.area_light((0, 0, 2.0), (0, 0, -1), 50.0, AreaShape.DISK, 0.5),
        scenes.sun_light((0.2, 0.1, -1.0), 2.0, angle_rad=0.05),
    ]
    _, r = render(plane_scene(lights), settings(W, H, shadow_samples=shadow_samples))
    assert r.stats.rays["shadow"] == 3 * shadow_samples * W * H
    assert r.plan.soft_shadow_lights == (3 if shadow_samples > 1 else 0)


def test_no_shadow_rays_without_lights_or_when_lights_cast_no_shadows():
    _, r = render(plane_scene([]), settings(W, H))
    assert r.stats.rays["shadow"] == 0
    light = point_light((0.3, 0.2, 2.0), 100.0, casts_shadows=False)
    img, r = render(plane_scene([light]), settings(W, H))
    assert r.stats.rays["shadow"] == 0 and img.rgba[..., 0].min() > 0  # lit all the same


def test_mirror_casts_one_reflection_ray_per_hit_and_only_when_depth_allows():
    mat = scenes.mirror((0.9, 0.9, 0.9))
    _, r = render(plane_scene([], mat=mat), settings(W, H, max_depth=1))
    assert r.stats.rays == {"camera": W * H, "shadow": 0, "reflection": W * H, "refraction": 0}
    _, r = render(plane_scene([], mat=mat), settings(W, H, max_depth=0))
    assert r.stats.rays["reflection"] == 0 and not r.plan.reflection


def test_glass_slab_casts_two_refraction_rays_per_camera_ray_and_no_reflections():
    """Constant (alpha) Fresnel on a slab: in through the top, out through the bottom."""
    mats = materials(diffuse(), scenes.glass(1.5, FresnelMode.CONSTANT))
    meshes = [grid_plane(-10, -10, 10, 10, cells=2), scenes.box_mesh((-8, -8, 0.5), (8, 8, 1.0), 1)]
    sc = scenes.scene(ortho_down((0, 0), 5.0, 4.0), mats, meshes)
    _, r = render(sc, settings(W, H))
    assert r.stats.rays == {"camera": W * H, "shadow": 0, "reflection": 0, "refraction": 2 * W * H}


def test_rays_below_the_contribution_threshold_are_not_cast():
    mat = scenes.mirror((1e-4, 1e-4, 1e-4))  # below min_contribution = 1e-3
    _, r = render(plane_scene([], mat=mat), settings(W, H, max_depth=4))
    assert r.plan.reflection and r.stats.rays["reflection"] == 0


def glass_scenes():
    """A glass ball over a floor, an open glass pane alone, a closed glass slab left into water
    that has no surface: rays through them may miss."""
    mats = materials(diffuse(), scenes.glass(1.5, FresnelMode.EXACT))
    floor = grid_plane(-10, -10, 10, 10, cells=2)
    pane = grid_plane(-1, -1, 1, 1, z=1.0, material=1, name="pane")
    ball = scenes.spheres([(0.0, 0.0, 1.0)], [0.8], [1])
    slab = scenes.box_mesh((-5.0, -5.0, -1.0), (5.0, 5.0, 1.0), material=1)  # fills the view
    cam = ortho_down((0, 0), 5.0, 4.0)
    light = [point_light((0.3, 0.2, 3.0), 100.0)]
    return {
        "analytic_ball": scenes.scene(cam, mats, [floor], ball, light),
        "open_pane": scenes.scene(cam, mats, [pane], lights=light),
        "sky_only": scenes.scene(cam, mats, [grid_plane(20, 20, 21, 21)], lights=light),
        "leaving_a_closed_box_into_water": scenes.scene(
            replace(cam, media=(1.33,)), mats, [slab], lights=light
        ),
    }


@pytest.mark.parametrize(
    "name", ["analytic_ball", "open_pane", "sky_only", "leaving_a_closed_box_into_water"]
)
def test_misses_that_may_happen_are_not_cast_again(name):
    _, r = render(glass_scenes()[name], settings(W, H))
    assert r.stats.retried == 0


def test_only_the_triangles_of_closed_transmissive_meshes_are_marked_closed():
    sc = glass_scenes()["open_pane"]
    ball = scenes.uv_sphere_mesh((0.0, 0.0, 2.0), 0.5, 16, 8, material=1)
    box = scenes.box_mesh((2.0, 2.0, 0.0), (3.0, 3.0, 1.0), material=0)  # closed, opaque
    sc.meshes += [ball, box]
    _, r = render(sc, settings(W, H))
    closed = r.geometry.triangles.closed
    assert closed.sum() == len(ball.triangles)
    assert closed[-len(box.triangles) - len(ball.triangles) : -len(box.triangles)].all()
