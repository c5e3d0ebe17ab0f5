"""The ambient term occluded by the scene (RenderSettings.ambient_occlusion_samples): a
floor's share of a uniform world's ambient light past an occluder, against closed forms."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import scenes

from engine.tracer.irradiance import ambient_by_normal
from engine.tracer.scene import World

KA, SIZE = 0.5, 16


def _floor_under(
    ceiling_height: float | None, distance: float = 2.0, rays: int = 64, world=None, **kw
):
    """(rgb, renderer): a floor of Ka 0.5 under a world of ambient 1 (or ``world``), seen
    from 0.5 m above (straight down), under a ceiling 2 km wide at ``ceiling_height``
    (None: none)."""
    floor = {"kd": scenes.BLACK, "ka": (KA,) * 3, "ks": scenes.BLACK, "mirror": scenes.BLACK}
    meshes = [scenes.grid_plane(-1000, -1000, 1000, 1000)]
    if ceiling_height is not None:
        meshes.append(scenes.grid_plane(-1000, -1000, 1000, 1000, z=ceiling_height))
    world = World(background=(0.0, 0.0, 0.0), ambient=(1.0, 1.0, 1.0)) if world is None else world
    world = replace(world, ao_distance=distance)
    sc = scenes.scene(
        scenes.ortho_down((0.0, 0.0), 0.5, 1.0, clip_start=0.01),
        scenes.materials(floor),
        meshes,
        world=world,
    )
    settings = scenes.settings(SIZE, SIZE, ambient_occlusion_samples=rays, **kw)
    image, renderer = scenes.render(sc, settings)
    return image.rgba[..., :3].astype(np.float64), renderer


def test_a_ceiling_within_the_distance_lets_through_the_cosine_share_below_its_edge():
    """Cosine-weighted rays at angle theta from the normal meet a ceiling h above within
    distance D where cos(theta) > h / D: what passes is P(cos < h / D) = (h / D)^2."""
    rgb, renderer = _floor_under(1.0, distance=2.0)
    assert rgb.mean() == pytest.approx(KA * 0.25, rel=0.01)
    assert rgb.std() < 0.1 * rgb.mean()  # every pixel near it, not a few bright ones
    assert renderer.plan.ambient_occlusion


def test_a_ceiling_beyond_the_distance_occludes_nothing():
    occluded, renderer = _floor_under(3.0, distance=2.0)
    assert (occluded == KA).all()
    assert renderer.stats.rays["shadow"] == 64 * SIZE * SIZE  # the rays were cast


def test_an_open_sky_renders_as_the_unoccluded_ambient_term():
    occluded, _ = _floor_under(None)
    classic, renderer = _floor_under(None, rays=0)
    assert (occluded == classic).all() and (classic == KA).all()
    assert renderer.stats.rays["shadow"] == 0
    assert "ambient occlusion: off, the ambient term is unoccluded" in renderer.plan.summary()


def test_each_hit_casts_its_rays_and_a_black_world_none():
    _, renderer = _floor_under(1.0, rays=4)
    assert renderer.stats.rays["shadow"] == 4 * SIZE * SIZE
    floor = {"kd": (0.5,) * 3, "ka": (KA,) * 3, "ks": scenes.BLACK, "mirror": scenes.BLACK}
    sc = scenes.scene(
        scenes.ortho_down((0.0, 0.0), 0.5, 1.0, clip_start=0.01),
        scenes.materials(floor),
        [scenes.grid_plane(-10, -10, 10, 10), scenes.grid_plane(-10, -10, 10, 10, z=1.0)],
    )
    _, dark = scenes.render(sc, scenes.settings(SIZE, SIZE, ambient_occlusion_samples=4))
    assert dark.stats.rays["shadow"] == 0 and not dark.plan.ambient_occlusion
    assert "no surface seen takes the world's ambient light" in dark.plan.summary()


def test_a_pixels_samples_share_out_one_set_of_directions():
    """At 16 samples of 4 rays the pixel's 64 directions are one stratified set: its share
    is far closer to (h / D)^2 than 64 independent rays come (RMS 0.054 over pixels)."""
    rgb, _ = _floor_under(1.0, rays=4, samples=16)
    error = rgb[..., 0] / KA - 0.25
    assert np.sqrt((error**2).mean()) < 0.025
    assert np.abs(error).max() < 0.07


def test_ambient_occlusion_does_not_depend_on_tiles_or_threads():
    a, _ = _floor_under(1.0, rays=4, samples=4, tile_size=8, threads=1)
    b, _ = _floor_under(1.0, rays=4, samples=4, tile_size=64, threads=2)
    assert (a == b).all()


def test_under_a_rising_world_each_ray_weighs_by_the_light_it_would_bring():
    """Under L = 1 + z (mean 1) the floor's open directions, cos(theta) < c = h / D, bring
    (1 / pi) of their cosine-weighted radiance: 2 (c^2 / 2 + c^3 / 3) = 1/3 at c = 1/2. The
    blocked cone holds the brightest sky, so the unweighted share, c^2 (1 + 2/3) = 5/12,
    would be a quarter too bright."""
    rgb, _ = _floor_under(1.0, distance=2.0, world=scenes.rising_world())
    assert rgb.mean() == pytest.approx(KA / 3.0, rel=0.01)


def test_a_sun_kept_in_the_ambient_light_is_occluded_by_its_own_ray():
    """An 8-bit map (its sun stays ambient light, no lamp) of a dim sky and a 255 sun 45
    degrees up, a box hiding the sun from the floor: the floor keeps the open share of
    the sky and none of the sun, within 6 % of the brute-force sum over directions (the
    hemisphere's rays alone left it 42 % too bright)."""
    from engine.tracer.textures import (
        Extension,
        ImageTexture,
        TextureCoordinates,
        environment,
        environment_mean,
    )

    h = 128
    latitude = ((np.arange(h) + 0.5) / h - 0.5) * np.pi
    pixels = np.full((h, 2 * h, 3), 1, np.uint8)
    sun_texels = (np.abs(latitude - np.radians(45.0)) < np.radians(3.0))[:, None] & (
        np.abs(np.arange(2 * h) - h // 2) <= 2
    )[None, :]
    pixels[sun_texels] = 255
    texture = ImageTexture(
        pixels,
        extension=Extension.REPEAT,
        coordinates=TextureCoordinates.GENERATED,
        projection="EQUIRECTANGULAR",
    )
    ambient = ambient_by_normal(texture)
    (sun,) = ambient.suns
    directions = np.random.default_rng(0).normal(size=(400000, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    up = directions[directions[:, 2] > 0.0]
    radiance = environment(texture, up)[:, 0]
    box_lo, box_hi = 1.5 * sun - 0.6, 1.5 * sun + 0.6
    with np.errstate(divide="ignore"):
        near = np.minimum(box_lo / up, box_hi / up).max(axis=1)
        far = np.maximum(box_lo / up, box_hi / up).min(axis=1)
    open_ = ~(far >= np.maximum(near, 0.0))
    truth = KA * 2.0 * (radiance * up[:, 2] * open_).mean()  # Ka E / pi, Monte Carlo
    world = World(
        background=(1.0, 1.0, 1.0),
        ambient=tuple(environment_mean(texture).tolist()),
        background_texture=texture,
        ambient_by_normal=ambient,
        ao_distance=50.0,
    )
    floor = {"kd": scenes.BLACK, "ka": (KA,) * 3, "ks": scenes.BLACK, "mirror": scenes.BLACK}
    sc = scenes.scene(
        scenes.ortho_down((0.0, 0.0), 0.3, 0.2, clip_start=0.01),
        scenes.materials(floor),
        [scenes.grid_plane(-100, -100, 100, 100), scenes.box_mesh(box_lo, box_hi)],
        world=world,
    )
    image, _ = scenes.render(sc, scenes.settings(8, 8, ambient_occlusion_samples=64, samples=4))
    assert image.rgba[..., 0].mean() == pytest.approx(truth, rel=0.06)
