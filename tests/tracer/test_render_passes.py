"""Mist, object and material index and position passes (engine.tracer.aovs), against
closed forms: Cycles' mist formula over exact camera distances, whole-number indices
from each pixel's first sample, and world positions of pixel centres."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scenes
from scenes import (
    diffuse,
    glass,
    grid_plane,
    materials,
    ortho_down,
    perspective_camera,
    render,
    settings,
    sun_light,
    translation,
    two_boxes_and_a_sphere,
)

from engine.tracer.renderer import Renderer
from engine.tracer.scene import FresnelMode
from engine.tracer.settings import PixelFilter
from engine.tracer.textures import CheckerTexture, TextureCoordinates

ALL = ("mist", "object_index", "material_index", "position")
HEIGHT = 10.0  # camera above the floor, m
MIST = (5.0, 10.0)  # start, depth (m)


def floor_scene(falloff: float = 1.0, camera=None):
    """A lit floor (object pass index 3, material 5) under a camera looking straight down."""
    floor = grid_plane(-40, -40, 40, 40, material=0)
    floor.instance_pass_index = np.array([3])
    camera = perspective_camera(translation((0.0, 0.0, HEIGHT))) if camera is None else camera
    return scenes.scene(
        camera,
        materials(diffuse(pass_index=5)),
        [floor],
        lights=[sun_light((0.0, 0.0, -1.0), 1.0)],
        world=scenes.black_world(mist=(*MIST, falloff)),
    )


def expected_mist(distance: np.ndarray, falloff: float) -> np.ndarray:
    """Cycles' mist pass, written from its definition: 0 before the start, 1 past start +
    depth, the falloff's power of the linear ramp between."""
    start, depth = MIST
    return np.clip((distance - start) / depth, 0.0, 1.0) ** falloff


@pytest.mark.parametrize("falloff", [1.0, 2.0, 0.5], ids=["linear", "quadratic", "inverse"])
def test_mist_follows_the_falloff_over_the_distance_from_the_camera(falloff):
    img, _ = render(floor_scene(falloff), settings(32, 32, passes=("mist",)))
    directions = scenes.perspective_pixel_directions(32, 32, 50.0, 36.0)
    distance = HEIGHT / -directions[..., 2]  # along each pixel-centre ray to z = 0
    np.testing.assert_allclose(img.aovs["mist"], expected_mist(distance, falloff), atol=2e-6)
    assert img.aovs["mist"].min() < img.aovs["mist"].max()  # distance, not depth, varies


def test_orthographic_mist_is_uniform_over_a_floor_at_one_depth():
    camera = ortho_down((0.0, 0.0), HEIGHT, 20.0)
    img, _ = render(floor_scene(2.0, camera), settings(16, 16, passes=("mist",)))
    np.testing.assert_allclose(img.aovs["mist"], expected_mist(np.array(HEIGHT), 2.0), atol=2e-6)


def test_mist_through_a_half_transparent_card_blends_the_card_and_the_floor():
    """Cycles adds each layer's unfogged share weighted by what reaches it and its opacity:
    a half-clear card 4 m away (no mist) over the floor 10 m away (mist 0.5)."""
    sc = floor_scene(1.0, ortho_down((0.0, 0.0), HEIGHT, 20.0))
    sc.materials = materials(diffuse(), glass(1.0, FresnelMode.CONSTANT, alpha=0.5))
    sc.meshes.append(grid_plane(-40, -40, 40, 40, z=HEIGHT - 4.0, material=1))
    img, r = render(sc, settings(8, 8, passes=("mist",)))
    card, floor = expected_mist(np.array(4.0), 1.0), expected_mist(np.array(HEIGHT), 1.0)
    expected = 1.0 - (0.5 * (1.0 - card) + 0.5 * (1.0 - floor))
    np.testing.assert_allclose(img.aovs["mist"], expected, atol=2e-6)
    assert r.stats.rays["refraction"] > 0


def test_pixels_that_see_only_background_have_full_mist_and_zero_indices_and_position():
    camera = perspective_camera(
        translation((0.0, 0.0, HEIGHT)) @ scenes.rotation((1.0, 0.0, 0.0), np.pi)
    )
    img, _ = render(floor_scene(camera=camera), settings(8, 8, passes=ALL))  # looks at the sky
    assert (img.aovs["mist"] == 1.0).all()
    for name in ("object_index", "material_index", "position"):
        assert (img.aovs[name] == 0.0).all()


def test_indices_are_whole_numbers_of_what_each_pixels_centre_sees():
    """16 Blackman-Harris samples: edges keep one object's index (the pixel centre's), never
    a blend; each shape's interior holds its own index."""
    st = settings(32, 32, samples=16, pixel_filter=PixelFilter.BLACKMAN_HARRIS, passes=ALL)
    img, _ = render(two_boxes_and_a_sphere(), st)
    objects, mats = img.aovs["object_index"], img.aovs["material_index"]
    assert set(np.unique(objects)) == {0.0, 3.0, 5.0, 7.0}
    assert set(np.unique(mats)) == {0.0, 2.0, 4.0}
    x, y = scenes.ortho_pixel_offsets(32, 32, 8.0)
    centre = {
        3: (np.abs(x + 2.0) < 0.9) & (np.abs(y) < 0.9),
        7: (np.abs(x - 2.0) < 0.9) & (np.abs(y) < 0.9),
        5: np.hypot(x, y - 2.5) < 0.9,
        0: (np.abs(x) < 0.9) & (np.abs(y + 2.5) < 0.9),
    }
    for index, inside in centre.items():
        assert (objects[inside] == index).all()
    assert (mats[centre[3]] == 2).all() and (mats[centre[5]] == 4).all()
    # Exactly as the pixel centre's ray sees it: the outline is a box's edge at x = -1.
    edge = np.abs(x + 1.0) < 4.0 / 32.0
    np.testing.assert_array_equal(objects[edge], np.where(x[edge] < -1.0, 3.0, 0.0))


def test_position_pass_holds_world_coordinates_of_pixel_centres_far_from_the_origin():
    """A floor 1e5 m from the origin, the camera above it: each pixel's position is its
    centre's point on the floor, in world space (not camera-relative), to float32 rounding."""
    offset = np.array([1e5, -2e5, 3e4])
    camera = scenes.ortho_camera(translation(offset + (0.0, 0.0, HEIGHT)), 20.0)
    sc = floor_scene(camera=camera)
    sc.meshes[0] = scenes.moved(grid_plane(-40, -40, 40, 40), translation(offset))
    st = settings(16, 16, samples=8, pixel_filter=PixelFilter.BLACKMAN_HARRIS, passes=ALL)
    img, _ = render(sc, st)
    x, y = scenes.ortho_pixel_offsets(16, 16, 20.0)
    expected = np.stack([x + offset[0], y + offset[1], np.full_like(x, offset[2])], axis=-1)
    spacing = float(np.spacing(np.float32(2e5)))
    np.testing.assert_allclose(img.aovs["position"], expected, atol=4 * spacing)


def test_passes_cast_no_rays_and_leave_the_image_and_other_passes_unchanged():
    st = settings(40, 30, samples=4, pixel_filter=PixelFilter.BLACKMAN_HARRIS)
    plain, r_plain = render(scenes.showcase_scene(), st)
    full, r_full = render(scenes.showcase_scene(), dataclasses.replace(st, passes=ALL))
    assert r_plain.stats.rays == r_full.stats.rays
    assert r_plain.stats.retried == r_full.stats.retried
    for name in ("rgba", "depth", "normal"):
        np.testing.assert_array_equal(getattr(plain, name), getattr(full, name))
    assert plain.aovs == {} and set(full.aovs) == set(ALL)


def test_passes_are_identical_for_any_tile_size_and_thread_count():
    st = settings(40, 30, samples=4, pixel_filter=PixelFilter.BLACKMAN_HARRIS, passes=ALL)
    reference, _ = render(scenes.showcase_scene(), dataclasses.replace(st, tile_size=64))
    tiled, _ = render(scenes.showcase_scene(), dataclasses.replace(st, tile_size=7, threads=2))
    for name in ALL:
        np.testing.assert_array_equal(reference.aovs[name], tiled.aovs[name])


def test_adaptive_sampling_keeps_indices_and_positions_of_the_first_sample():
    st = settings(32, 32, samples=16, pixel_filter=PixelFilter.BLACKMAN_HARRIS, passes=ALL)
    full, _ = render(two_boxes_and_a_sphere(), st)
    adaptive, r = render(two_boxes_and_a_sphere(), dataclasses.replace(st, adaptive_threshold=0.01))
    assert r.stats.rays["camera"] < full.rgba.shape[0] * full.rgba.shape[1] * 16
    for name in ("object_index", "material_index", "position"):
        np.testing.assert_array_equal(adaptive.aovs[name], full.aovs[name])
    np.testing.assert_allclose(adaptive.aovs["mist"], full.aovs["mist"], atol=0.02)


def test_depth_is_the_first_samples_so_edges_hold_one_surfaces_depth():
    """As in Cycles: a box's outline shows the box top's depth or the floor's, never a mean
    of both (which would put a halo between them in a Z defocus)."""
    st = settings(32, 32, samples=16, pixel_filter=PixelFilter.BLACKMAN_HARRIS)
    img, _ = render(two_boxes_and_a_sphere(), st)
    floor_or_box = np.isclose(img.depth, HEIGHT) | np.isclose(img.depth, HEIGHT - 2.0)
    on_sphere = img.depth < HEIGHT - 1.0 + 1e-6  # the sphere's depths are a range
    assert (floor_or_box | on_sphere).all()


def test_motion_blur_passes_come_from_the_instant_the_first_sample_sees():
    """A box moving 2 m across the shutter: its index marks the pixels whose first sample's
    instant saw it, still whole numbers."""

    def instant(x: float):
        sc = two_boxes_and_a_sphere()
        sc.meshes[1] = scenes.moved(sc.meshes[1], translation((x, 0.0, 0.0)))
        sc.meshes[1].instance_pass_index = np.array([3])
        return sc

    st = settings(32, 32, samples=8, pixel_filter=PixelFilter.BOX, passes=ALL)
    img = Renderer([instant(x) for x in (-1.0, -0.5, 0.0, 0.5)], st).render_image()
    assert set(np.unique(img.aovs["object_index"])) <= {0.0, 3.0, 5.0, 7.0}
    assert (img.aovs["object_index"] == 3.0).sum() > 0


def test_a_moving_camera_measures_depth_and_mist_from_the_frames_camera():
    """As Cycles: the instants' cameras move 2 m along the view axis, the passes still see
    the floor from where the camera is at the frame (10 m)."""
    frame = ortho_down((0.0, 0.0), HEIGHT, 20.0)
    instants = []
    for height in (9.0, 9.5, 10.5, 11.0):
        sc = floor_scene(1.0, ortho_down((0.0, 0.0), height, 20.0))
        sc.pass_camera = frame
        instants.append(sc)
    st = settings(16, 16, samples=8, pixel_filter=PixelFilter.BOX, passes=("mist",))
    img = Renderer(instants, st).render_image()
    np.testing.assert_allclose(img.depth, HEIGHT, rtol=1e-6)
    np.testing.assert_allclose(img.aovs["mist"], expected_mist(np.array(HEIGHT), 1.0), atol=1e-6)


def test_mist_through_an_alpha_mask_follows_its_opacity():
    """A card whose mask is half clear (a grey texture of 0.5) 4 m from the camera over the
    floor 10 m away: as a half-transparent card would."""
    sc = floor_scene(1.0, ortho_down((0.0, 0.0), HEIGHT, 20.0))
    sc.textures = [CheckerTexture((0.5, 0.5, 0.5), (0.5, 0.5, 0.5), 1.0, TextureCoordinates.OBJECT)]
    card = {**diffuse(), "alpha_texture": 0, "ior": 1.0, "fresnel": int(FresnelMode.CONSTANT)}
    sc.materials = materials(diffuse(), card)
    sc.meshes.append(grid_plane(-40, -40, 40, 40, z=HEIGHT - 4.0, material=1))
    img, _ = render(sc, settings(8, 8, passes=("mist",)))
    card_mist, floor_mist = expected_mist(np.array(4.0), 1.0), expected_mist(np.array(HEIGHT), 1.0)
    expected = 1.0 - (0.5 * (1.0 - card_mist) + 0.5 * (1.0 - floor_mist))
    np.testing.assert_allclose(img.aovs["mist"], expected, atol=2e-6)


def test_adaptive_sampling_keeps_the_first_samples_depth():
    st = settings(32, 32, samples=16, pixel_filter=PixelFilter.BLACKMAN_HARRIS)
    full, _ = render(two_boxes_and_a_sphere(), st)
    adaptive, _ = render(two_boxes_and_a_sphere(), dataclasses.replace(st, adaptive_threshold=0.01))
    np.testing.assert_array_equal(adaptive.depth, full.depth)


def test_unknown_pass_names_are_refused_before_anything_renders():
    with pytest.raises(ValueError, match="unknown render passes"):
        Renderer(two_boxes_and_a_sphere(), settings(8, 8, passes=("mist", "cryptomatte")))
