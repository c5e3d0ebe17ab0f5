"""The ambient term occluded by the scene against Cycles: a white floor under a uniform
grey world, a black cube standing on it, no lamps. Cycles' floor takes the world's light
that the cube leaves it (the black cube reflects none), which is what Whitted's ambient
occlusion rays find."""

from __future__ import annotations

import blender_support as bs
import numpy as np
import pytest

GREY = 0.5


def _floor_and_cube(engine: str, rays: int, distance: float = 100.0):
    import bpy

    scene = bs.engine_scene(engine, (32, 32), cycles_samples=512, whitted_samples=16)
    scene.whitted.ambient_occlusion_samples = rays
    background = scene.world.node_tree.nodes["Background"]
    background.inputs["Color"].default_value = (GREY, GREY, GREY, 1.0)
    background.inputs["Strength"].default_value = 1.0
    scene.world.light_settings.distance = distance
    bs.add_camera(scene, location=(0, 0, 5), type="ORTHO", ortho_scale=4.0)
    for name, colour, primitive, kwargs in (
        ("floor", 1.0, "plane", {"size": 40.0}),
        ("cube", 0.0, "cube", {"size": 1.0, "location": (0.0, 0.0, 0.5)}),
    ):
        material = bpy.data.materials.new(name)
        nodes = material.node_tree.nodes
        nodes.remove(nodes["Principled BSDF"])
        shader = nodes.new("ShaderNodeBsdfDiffuse")
        shader.inputs["Color"].default_value = (colour, colour, colour, 1.0)
        material.node_tree.links.new(shader.outputs[0], nodes["Material Output"].inputs["Surface"])
        bs.add_mesh(scene, primitive, material, **kwargs)
    return scene


def _render(engine: str, tmp_path, rays: int = 16, **kw) -> np.ndarray:
    scene = _floor_and_cube(engine, rays, **kw)
    return bs.render(scene, tmp_path / f"{engine}{rays}.exr")["rgba"][..., 0].astype(np.float64)


def test_a_cube_occludes_the_floors_ambient_light_as_it_shadows_cycles_world_light(addon, tmp_path):
    whitted, cycles = _render("WHITTED", tmp_path), _render("CYCLES", tmp_path)
    floor = cycles > 1e-3  # the cube's black top is 0 in both
    near = floor & (np.hypot(*np.mgrid[-15.5:16.5, -15.5:16.5] / 8.0) < 1.0)  # within 0.5 m
    assert cycles[near].mean() < 0.8 * GREY  # the cube darkens the floor next to it
    assert whitted[near].mean() == pytest.approx(cycles[near].mean(), rel=0.01)
    assert whitted[floor].mean() == pytest.approx(cycles[floor].mean(), rel=0.005)
    rings = [
        floor & (np.abs(np.hypot(*np.mgrid[-15.5:16.5, -15.5:16.5]) - r) < 1.5) for r in (5, 9, 13)
    ]
    for ring in rings:  # the darkening fades with the distance from the cube, as in Cycles
        assert whitted[ring].mean() == pytest.approx(cycles[ring].mean(), rel=0.01)


def test_without_its_rays_the_ambient_term_stays_unoccluded(addon, tmp_path):
    whitted = _render("WHITTED", tmp_path, rays=0)
    floor = whitted > 1e-3
    assert whitted[floor] == pytest.approx(GREY, rel=1e-5)


def test_a_short_distance_keeps_the_occlusion_to_the_cubes_foot(addon, tmp_path):
    """Within 0.05 m only what touches the floor occludes it: the floor away from the cube
    takes the whole ambient light."""
    whitted = _render("WHITTED", tmp_path, distance=0.05)
    radius = np.hypot(*np.mgrid[-15.5:16.5, -15.5:16.5])
    far = radius > 8.0  # beyond 1 m from the centre
    assert whitted[far] == pytest.approx(GREY, rel=1e-5)
    foot = (radius > 4.0) & (radius < 4.8) & (whitted > 1e-3)  # the floor along the faces
    assert whitted[foot].mean() < 0.97 * GREY
