"""Textures against their definitions: what each pixel centre of a textured plane shows.

A plane z = 0 lit by a sun straight above (E = strength) is seen by an orthographic
camera looking down, so pixel (i, j) shows the known world point (x_i, y_j, 0)
(tests/scenes.py). A Lambert surface there has radiance C Kd/pi E, C the texture's
colour at that point, computed here from Cycles' definitions of the textures.
"""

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
    render,
    settings,
    sun_light,
)

from engine.tracer.errors import SceneError
from engine.tracer.renderer import Renderer
from engine.tracer.scene import World
from engine.tracer.settings import WorkerKind
from engine.tracer.texcoords import sphere_coordinates
from engine.tracer.textures import (
    CheckerTexture,
    Extension,
    ImageTexture,
    Interpolation,
    TextureCoordinates,
    environment,
    environment_mean,
    evaluate,
)

SIZE = 32
SCALE = 4.0  # the camera sees [-2, 2]^2
HALF = 3.0  # the plane spans [-3, 3]^2
STRENGTH = 2.0
KD = 0.5
RTOL = 1e-5

MAP = "EQUIRECTANGULAR"  # an Environment Texture's projection: a world map


def uv_plane(material: int = 0, half: float = HALF):
    """The plane [-half, half]^2 with UV (0, 0) at (-half, -half) and (1, 1) at (half, half)."""
    mesh = grid_plane(-half, -half, half, half, cells=1, material=material)
    uv = (mesh.vertices[:, :2] + half) / (2.0 * half)
    return replace(mesh, corner_uvs=uv[mesh.triangles])


def render_textured(texture, mesh=None, world=None, **st):
    """RGB (h, w, 3) of the lit plane with ``texture`` on its material, the points seen
    (h, w, 3) and the renderer."""
    mats = materials(diffuse((KD, KD, KD), texture=0))
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, SCALE),
        mats,
        [uv_plane() if mesh is None else mesh],
        lights=[sun_light((0.0, 0.0, -1.0), STRENGTH)],
        world=world,
    )
    sc.textures = [texture]
    img, renderer = render(sc, settings(SIZE, SIZE, **st))
    x, y = ortho_pixel_offsets(SIZE, SIZE, SCALE)
    points = np.stack([x, y, np.zeros_like(x)], axis=-1)
    return img.rgba[..., :3].astype(np.float64), points, renderer


def lit(color: np.ndarray) -> np.ndarray:
    return color * KD / np.pi * STRENGTH


def checker_reference(p: np.ndarray, scale: float, c1, c2) -> np.ndarray:
    """Cycles' checker: nudge, cell parities, colour 1 where (x even == y even) == z odd."""
    q = (p * scale + 1e-6) * 0.999999
    parity = np.abs(np.floor(q)).astype(np.int64) % 2
    first = (parity[..., 0] == parity[..., 1]) == (parity[..., 2] == 1)
    return np.where(first[..., None], c1, c2)


def test_checker_on_generated_coordinates_follows_cycles_cell_parity():
    c1, c2 = np.array([0.9, 0.2, 0.1]), np.array([0.1, 0.3, 0.8])
    rgb, p, _ = render_textured(CheckerTexture(tuple(c1), tuple(c2), scale=5.0))
    generated = (p + HALF) / (2.0 * HALF)  # the plane's bounding box
    generated[..., 2] = 0.5  # a flat box: zero half size maps to 0.5
    np.testing.assert_allclose(rgb, lit(checker_reference(generated, 5.0, c1, c2)), rtol=RTOL)
    assert len(np.unique(rgb.reshape(-1, 3), axis=0)) == 2


def test_checker_on_object_coordinates_with_a_mapping_scale():
    c1, c2 = (1.0, 1.0, 1.0), (0.0, 0.5, 0.0)
    mapping = np.diag([2.0, 2.0, 2.0, 1.0])
    texture = CheckerTexture(c1, c2, 1.0, TextureCoordinates.OBJECT, mapping)
    rgb, p, _ = render_textured(texture)
    np.testing.assert_allclose(rgb, lit(checker_reference(2.0 * p, 1.0, c1, c2)), rtol=RTOL)


def image_4x4() -> np.ndarray:
    """A 4x4 image whose texels all differ: red = column, green = row (from the bottom)."""
    j, i = np.mgrid[0:4, 0:4]
    return np.stack([(i + 1) / 4.0, (j + 1) / 4.0, np.full((4, 4), 0.5)], -1).astype(np.float32)


def test_closest_image_shows_the_texel_each_uv_falls_in():
    pixels = image_4x4()
    rgb, p, _ = render_textured(ImageTexture(pixels, Interpolation.CLOSEST))
    uv = (p[..., :2] + HALF) / (2.0 * HALF)
    i, j = np.floor(uv[..., 0] * 4).astype(int), np.floor(uv[..., 1] * 4).astype(int)
    np.testing.assert_allclose(rgb, lit(pixels[j, i].astype(np.float64)), rtol=RTOL)


def test_linear_image_interpolates_between_texel_centres():
    pixels = image_4x4()
    rgb, p, _ = render_textured(ImageTexture(pixels, Interpolation.LINEAR, Extension.EXTEND))
    uv = (p[..., :2] + HALF) / (2.0 * HALF)
    # Red rises by 1/4 per texel and green likewise: linear in u and v between the first
    # and last texel centres, constant (EXTEND) beyond them.
    x = np.clip(uv[..., 0] * 4 - 0.5, 0.0, 3.0)
    y = np.clip(uv[..., 1] * 4 - 0.5, 0.0, 3.0)
    expected = np.stack([(x + 1) / 4, (y + 1) / 4, np.full_like(x, 0.5)], -1)
    np.testing.assert_allclose(rgb, lit(expected), rtol=RTOL)


@pytest.mark.parametrize(
    ("extension", "expected"),
    [
        (Extension.REPEAT, [0.25, 1.0, 0.25, 1.0]),
        (Extension.EXTEND, [0.25, 1.0, 1.0, 1.0]),
        (Extension.CLIP, [0.25, 1.0, 0.0, 0.0]),
        (Extension.MIRROR, [0.25, 1.0, 1.0, 0.25]),
    ],
)
def test_image_extension_modes_outside_the_unit_square(extension, expected):
    """Texel columns' red is (i + 1)/4; u = 0.1, 0.9 inside, 1.1 and 1.9 outside."""
    texture = ImageTexture(image_4x4(), Interpolation.CLOSEST, extension)
    u = np.array([0.1, 0.9, 1.1, 1.9])
    coords = np.stack([u, np.full(4, 0.6), np.zeros(4)], axis=1)
    np.testing.assert_allclose(evaluate(texture, coords)[:, 0], expected)


@pytest.mark.parametrize(
    ("extension", "expected"),
    [
        (Extension.REPEAT, [0.625, 0.625, 0.25 * 1.0 + 0.75 * 0.25, 0.25]),
        (Extension.EXTEND, [0.25, 1.0, 1.0, 1.0]),
        (Extension.CLIP, [0.125, 0.5, 0.25, 0.0]),
        (Extension.MIRROR, [0.25, 1.0, 1.0, 1.0]),
    ],
)
def test_linear_interpolation_across_the_image_border(extension, expected):
    """Texel columns' red is (i + 1)/4, centres at u = (i + 0.5)/4. At u = 0 and 1 the two
    nearest texels are the border texels (REPEAT: the first and the last; EXTEND, MIRROR:
    the border one twice; CLIP: the border one and black). u = 1 + 1/16 lies a quarter texel
    beyond the last centre, u = 1 + 1/8 half a texel beyond it."""
    texture = ImageTexture(image_4x4(), Interpolation.LINEAR, extension)
    u = np.array([0.0, 1.0, 1.0 + 1.0 / 16.0, 1.0 + 1.0 / 8.0])
    coords = np.stack([u, np.full(4, 0.6), np.zeros(4)], axis=1)
    np.testing.assert_allclose(evaluate(texture, coords)[:, 0], expected)


def test_closest_repeat_wraps_negative_coordinates():
    texture = ImageTexture(image_4x4(), Interpolation.CLOSEST, Extension.REPEAT)
    coords = np.array([[-0.1, 0.6, 0.0], [-1.9, 0.6, 0.0]])  # texel 3, then texel 0
    np.testing.assert_allclose(evaluate(texture, coords)[:, 0], [1.0, 0.25])


def test_srgb_encoded_images_interpolate_the_encoding_then_decode():
    """Cycles keeps 8-bit sRGB images encoded and decodes after interpolating: halfway
    between encoded 0 and 1 is decode(0.5) = ((0.5 + 0.055)/1.055)^2.4, not 0.5."""
    pixels = np.array([[[0.0] * 3, [1.0] * 3]], np.float32)  # two texels, one row
    texture = ImageTexture(pixels, Interpolation.LINEAR, Extension.EXTEND, srgb_encoded=True)
    coords = np.array([[0.5, 0.5, 0.0], [0.25, 0.5, 0.0], [0.75, 0.5, 0.0]])
    np.testing.assert_allclose(
        evaluate(texture, coords)[:, 0], [((0.5 + 0.055) / 1.055) ** 2.4, 0.0, 1.0], rtol=1e-12
    )


@pytest.mark.parametrize(("ka", "tinted"), [(0.4, 0.4), (0.7, KD)])
def test_texture_tints_the_diffuse_share_of_ambient_but_not_the_highlight_or_emission(ka, tinted):
    """Ka below Kd is tinted whole; above it (a Principled row: Kd + the highlight lobe's
    albedo) only its Kd part."""
    color = np.array([0.2, 0.6, 1.0])
    texture = ImageTexture(np.broadcast_to(color, (1, 1, 3)).astype(np.float32))
    ambient = np.array([0.3, 0.3, 0.3])
    row = diffuse((KD, KD, KD), ka=(ka, ka, ka), emission=(0.05, 0.0, 0.0), texture=0)
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, SCALE),
        materials(row),
        [uv_plane()],
        world=World(background=(0, 0, 0), ambient=tuple(ambient)),
    )
    sc.textures = [texture]
    img, _ = render(sc, settings(8, 8))
    expected = (color * tinted + (ka - tinted)) * ambient + np.array([0.05, 0.0, 0.0])
    np.testing.assert_allclose(img.rgba[..., :3], np.broadcast_to(expected, (8, 8, 3)), rtol=RTOL)


def test_a_mirrored_instance_shows_the_texture_mirrored():
    pixels = image_4x4()
    flip = np.diag([-1.0, 1.0, 1.0, 1.0])  # x -> -x: det < 0, winding swapped in the bake
    mesh = replace(uv_plane(), instances=flip[None])
    rgb, p, _ = render_textured(ImageTexture(pixels, Interpolation.CLOSEST), mesh)
    uv = (np.stack([-p[..., 0], p[..., 1]], -1) + HALF) / (2.0 * HALF)
    i, j = np.floor(uv[..., 0] * 4).astype(int), np.floor(uv[..., 1] * 4).astype(int)
    np.testing.assert_allclose(rgb, lit(pixels[j, i].astype(np.float64)), rtol=RTOL)


def test_textures_cast_no_rays_and_say_so_in_the_plan():
    texture = CheckerTexture((1.0, 1.0, 1.0), (0.0, 0.0, 0.0))
    _, _, textured = render_textured(texture)
    untextured = replace(textured.scene.materials, texture=None)  # None: -1 for every row
    plain = Renderer(replace(textured.scene, materials=untextured, textures=[]), textured.settings)
    plain.render_image()
    assert textured.stats.rays == plain.stats.rays
    assert "textures: 1 looked up" in textured.plan.summary()
    assert "textures: off" in plain.plan.summary()
    assert not plain.geometry.triangles.texcoords  # no coordinates baked without a texture


def test_textured_images_do_not_depend_on_tiles_threads_or_processes():
    texture = ImageTexture(image_4x4(), Interpolation.LINEAR)
    a, _, _ = render_textured(texture, samples=4, tile_size=8, threads=2)
    b, _, _ = render_textured(texture, samples=4, tile_size=64, threads=1)
    c, _, in_processes = render_textured(
        texture, samples=4, tile_size=16, threads=2, workers=WorkerKind.PROCESSES
    )
    assert in_processes.stats.workers == "2 processes"
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, c)


def test_sphere_coordinates_at_the_poles_and_the_equator():
    d = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    uv = sphere_coordinates(TextureCoordinates.UV, d)
    np.testing.assert_allclose(uv[:, 1], [1.0, 0.0, 0.5, 0.5])
    np.testing.assert_allclose(uv[2:, 0], [0.5, 0.75])
    generated = sphere_coordinates(TextureCoordinates.GENERATED, d)
    np.testing.assert_allclose(generated[0], [0.5, 0.5, 1.0])


def test_a_checker_on_an_analytic_sphere_splits_it_by_hemisphere():
    """Generated coordinates (d + 1)/2, mapped by (x, y, z) -> (0, 0, 2z): cell z = 1 (odd,
    colour 1) above the equator, 0 (colour 2) below it."""
    c1, c2 = (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)
    mats = materials(diffuse((KD, KD, KD), texture=0))
    cam = scenes.ortho_camera(scenes.look_at((5.0, 0.0, 0.0), (0.0, 0.0, 0.0)), 3.0)
    sc = scenes.scene(
        cam,
        mats,
        sph=scenes.spheres([(0.0, 0.0, 0.0)], [1.0], [0]),
        lights=[sun_light((-1.0, 0.0, 0.0), STRENGTH)],
    )
    sc.textures = [CheckerTexture(c1, c2, 1.0, mapping=np.diag([0.0, 0.0, 2.0, 1.0]))]
    img, _ = render(sc, settings(16, 16))
    rgb = img.rgba[..., :3]
    top, bottom = rgb[11, 8], rgb[4, 8]  # rows from the bottom
    assert top[0] > 0.0 and top[2] == 0.0
    assert bottom[2] > 0.0 and bottom[0] == 0.0


@pytest.mark.parametrize(
    "texture",
    [
        ImageTexture(np.zeros((0, 4, 3), np.float32)),
        ImageTexture(np.full((2, 2, 3), np.nan, np.float32)),
        CheckerTexture((1.0, 1.0, 1.0), (0.0, 0.0, 0.0), scale=np.inf),
        ImageTexture(np.ones((2, 2, 3), np.float32), mapping=np.eye(3)),
    ],
)
def test_textures_that_cannot_be_looked_up_are_refused(texture):
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, SCALE), materials(diffuse(texture=0)), [uv_plane()]
    )
    sc.textures = [texture]
    with pytest.raises(SceneError):
        Renderer(sc, settings(4, 4))


def test_a_material_referring_to_a_missing_texture_is_refused():
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, SCALE), materials(diffuse(texture=2)), [uv_plane()]
    )
    with pytest.raises(SceneError, match="texture"):
        Renderer(sc, settings(4, 4))


def test_environment_map_directions_follow_cycles_equirectangular_layout():
    """+X is the map's centre, +Y a quarter to the left of it, -Y a quarter to the right,
    +Z the top row; the elevation rises linearly in v."""
    pixels = np.zeros((64, 128, 3), np.float32)
    j, i = np.mgrid[0:64, 0:128]
    pixels[..., 0], pixels[..., 1] = (i + 0.5) / 128, (j + 0.5) / 64  # red = u, green = v
    texture = ImageTexture(pixels, Interpolation.LINEAR, Extension.REPEAT, projection=MAP)
    d = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, -1.0, 0], [1.0, 0, np.tan(0.3)]])
    seen = environment(texture, d)
    np.testing.assert_allclose(seen[:3, 0], [0.5, 0.25, 0.75], atol=1e-6)
    np.testing.assert_allclose(seen[:, 1], [0.5, 0.5, 0.5, 0.5 + 0.3 / np.pi], atol=1e-6)


def test_environment_mean_weights_rows_by_solid_angle():
    constant = ImageTexture(np.full((8, 16, 3), 0.25, np.float32), projection=MAP)
    np.testing.assert_allclose(environment_mean(constant), [0.25] * 3, rtol=1e-12)
    bright_top = np.zeros((64, 8, 3), np.float32)
    bright_top[48:] = 1.0  # latitudes above 45 degrees: (1 - sin 45)/2 = 15 % of the sphere
    mean = environment_mean(ImageTexture(bright_top, projection=MAP))
    np.testing.assert_allclose(mean, [(1 - np.sqrt(0.5)) / 2] * 3, rtol=1e-3)


def test_camera_rays_that_escape_see_the_environment_map_in_their_direction():
    pixels = np.random.default_rng(3).uniform(0.0, 1.0, (32, 64, 3)).astype(np.float32)
    texture = ImageTexture(pixels, Interpolation.LINEAR)
    camera = scenes.perspective_camera(scenes.look_at((0, 0, 0), (1.0, 0.3, 0.2)), 20.0)
    world = World(background=(2.0, 2.0, 2.0), ambient=(0, 0, 0), background_texture=texture)
    sc = scenes.scene(camera, materials(diffuse()), world=world)
    img, _ = render(sc, settings(16, 12))
    directions = scenes.world_directions(
        camera.matrix, scenes.perspective_pixel_directions(16, 12, 20.0, 36.0)
    )
    expected = 2.0 * environment(texture, directions.reshape(-1, 3)).reshape(12, 16, 3)
    np.testing.assert_allclose(img.rgba[..., :3], expected, rtol=1e-5, atol=1e-6)


def test_a_turned_analytic_sphere_carries_its_texture_with_it():
    """The sphere's object is turned 90 degrees about X, so its +Z axis points along world
    -Y: the hemisphere split of the previous test now runs down the image, colour 1 (object
    z > 0) on the left (the camera on +X sees +Y on its right)."""
    c1, c2 = (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)
    spheres = scenes.spheres([(0.0, 0.0, 0.0)], [1.0], [0])
    spheres.object_matrices = scenes.rotation((1.0, 0.0, 0.0), np.pi / 2)[None]
    cam = scenes.ortho_camera(scenes.look_at((5.0, 0.0, 0.0), (0.0, 0.0, 0.0)), 3.0)
    sc = scenes.scene(
        cam,
        materials(diffuse((KD, KD, KD), texture=0)),
        sph=spheres,
        lights=[sun_light((-1.0, 0.0, 0.0), STRENGTH)],
    )
    sc.textures = [CheckerTexture(c1, c2, 1.0, mapping=np.diag([0.0, 0.0, 2.0, 1.0]))]
    img, _ = render(sc, settings(16, 16))
    left, right = img.rgba[8, 4, :3], img.rgba[8, 11, :3]
    assert left[0] > 0.0 and left[2] == 0.0
    assert right[2] > 0.0 and right[0] == 0.0


def test_object_coordinates_on_a_sphere_undo_its_objects_scale_and_place():
    """Object coordinates are the hit point in the object's own space: a sphere of radius 2
    (object scale 2, mesh radius 1) at (0, 0, 3) seen from above shows (x/2, y/2, 1) at the
    world point (x, y, 3 + ...) on its top."""
    matrix = scenes.translation((0.0, 0.0, 3.0)) @ np.diag([2.0, 2.0, 2.0, 1.0])
    spheres = scenes.spheres([(0.0, 0.0, 3.0)], [2.0], [0])
    spheres.object_matrices = matrix[None]
    pixels = np.zeros((1, 2, 3), np.float32)
    pixels[0, 1] = 1.0  # u >= 0.5 white: object x >= 0 with a mapping u = x/2 + 1/2
    texture = ImageTexture(
        pixels,
        Interpolation.CLOSEST,
        Extension.EXTEND,
        TextureCoordinates.OBJECT,
        mapping=scenes.translation((0.5, 0.0, 0.0)) @ np.diag([0.5, 1.0, 1.0, 1.0]),
    )
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 10.0, 2.0),
        materials(diffuse((KD, KD, KD), texture=0)),
        sph=spheres,
        lights=[sun_light((0.0, 0.0, -1.0), STRENGTH)],
    )
    sc.textures = [texture]
    img, _ = render(sc, settings(8, 8))
    x, _ = ortho_pixel_offsets(8, 8, 2.0)
    white = img.rgba[..., 0] > 0.0
    np.testing.assert_array_equal(white, x >= 0.0)


def test_generated_coordinates_come_from_the_undeformed_mesh_and_its_texture_space():
    """A mesh deformed (shape keys, armatures) keeps the texture where its undeformed
    vertices put it: here the plane is drawn shifted by +1 in x, but a checker on generated
    coordinates follows the undeformed plane, and an explicit texture space sets the cells."""
    plane = uv_plane()
    moved = replace(
        plane,
        vertices=plane.vertices + (1.0, 0.0, 0.0),
        undeformed=plane.vertices,
        texture_space=(np.zeros(3), np.array([HALF, HALF, 1.0])),
    )
    c1, c2 = np.array([1.0, 1.0, 1.0]), np.array([0.0, 0.0, 0.0])
    rgb, p, _ = render_textured(CheckerTexture(tuple(c1), tuple(c2), scale=2.0), moved)
    undeformed = p - (1.0, 0.0, 0.0)  # the undeformed point each pixel's surface point had
    generated = (undeformed + (HALF, HALF, 0.0)) / (2.0 * HALF)
    generated[..., 2] = 0.5
    np.testing.assert_allclose(rgb, lit(checker_reference(generated, 2.0, c1, c2)), rtol=RTOL)


def test_8_bit_images_look_up_as_their_values_over_255():
    as_float = image_4x4()
    as_bytes = np.round(as_float * 255.0).astype(np.uint8)
    coords = np.random.default_rng(2).uniform(-0.5, 1.5, (500, 3))
    for interpolation in Interpolation:
        got = evaluate(ImageTexture(as_bytes, interpolation), coords)
        want = evaluate(ImageTexture(as_bytes.astype(np.float32) / 255.0, interpolation), coords)
        np.testing.assert_allclose(got, want, rtol=1e-6)


@pytest.mark.parametrize("roughness", [0.2, 0.5, 0.8])
def test_a_roughness_texture_sets_the_highlights_exponent_and_keeps_its_albedo(roughness):
    """A grey texel of value r (luminance r) on a highlight-only plane under a tilted sun:
    the highlight is Ks' lobe(n) E (N.L) (scenes.highlight_lobe) with n = 2/r^4 - 2 and
    Ks' = Ks rho(e)/rho(n), rho the lobe's directional albedo (e the material's exponent)."""
    from engine.tracer.lobes import blinn_phong_albedo

    e, ks = 50.0, 0.4
    row = {
        "kd": (0.0,) * 3,
        "ka": (0.0,) * 3,
        "ks": (ks,) * 3,
        "shininess": e,
        "mirror": (0.0,) * 3,
    }
    sc = scenes.scene(
        ortho_down((0.0, 0.0), 5.0, SCALE),
        materials({**row, "roughness_texture": 0}),
        [uv_plane()],
        lights=[sun_light((-0.3, 0.0, -1.0), STRENGTH)],
    )
    sc.textures = [ImageTexture(np.full((1, 1, 3), roughness, np.float32))]
    img, _ = render(sc, settings(4, 4))
    n = 2.0 / roughness**4 - 2.0
    toward = np.array([0.3, 0.0, 1.0]) / np.linalg.norm([0.3, 0.0, 1.0])
    half = (toward + (0, 0, 1)) / np.linalg.norm(toward + (0, 0, 1))
    ks_hit = ks * blinn_phong_albedo(e) / blinn_phong_albedo(n)
    lobe = scenes.highlight_lobe(n, half[2], toward[2], 1.0)
    expected = ks_hit * lobe * STRENGTH * toward[2]
    np.testing.assert_allclose(img.rgba[..., :3], expected, rtol=1e-5)


def test_sphere_and_tube_projections_wrap_the_unit_cube_around_its_centre():
    """Cycles' map_to_sphere and map_to_tube of the point moved to [-1, 1]^3: longitude
    0.5 - atan2(x, y) / 2 pi (sphere) or (1 - atan2(x, y) / pi) / 2 (tube), latitude
    1 - acos(z / |p|) / pi or height (z + 1) / 2; 0 at the centre and on the axis."""
    from engine.tracer.textures import _projected

    points = np.array([[0.5, 1.0, 0.5], [1.0, 0.5, 0.5], [0.5, 0.5, 1.0], [0.5, 0.5, 0.5]])
    u, v = _projected("SPHERE", points)
    np.testing.assert_allclose(u, [0.5, 0.25, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(v, [0.5, 0.5, 1.0, 0.0], atol=1e-12)
    u, v = _projected("TUBE", points)
    np.testing.assert_allclose(u, [0.5, 0.25, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(v, [0.5, 0.5, 0.0, 0.0], atol=1e-12)


def test_spheres_sharing_a_frame_read_the_objects_coordinates_across_them():
    """Two points of one cloud (frame_index 0, 0) in an object placed at x = 10: object x is
    world x - 10 across both, so a checker of cells 10 m wide in object x colours the left
    sphere (world x 9, cell -1) with colour 1 and the right (world x 11, cell 0) with colour
    2, each wholly (frames of their own would centre each sphere's coordinates on it)."""
    c1, c2 = (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)
    spheres = scenes.spheres([(9.0, 0.0, 0.0), (11.0, 0.0, 0.0)], [0.5, 0.5], [0, 0])
    spheres.object_matrices = scenes.translation((10.0, 0.0, 0.0))[None]
    spheres.frame_index = np.zeros(2, np.int32)
    cam = scenes.ortho_camera(scenes.look_at((10.0, 0.0, 5.0), (10.0, 0.0, 0.0)), 4.0)
    sc = scenes.scene(
        cam,
        materials(diffuse((KD, KD, KD), texture=0)),
        sph=spheres,
        lights=[sun_light((0.0, 0.0, -1.0), STRENGTH)],
    )
    checker = CheckerTexture(
        c1, c2, 1.0, TextureCoordinates.OBJECT, mapping=np.diag([0.1, 0.0, 0.0, 1.0])
    )
    sc.textures = [checker]
    img, renderer = render(sc, settings(16, 16))
    left, right = img.rgba[:, :8, :3], img.rgba[:, 8:, :3]
    assert (left[..., 0] > 0.0).sum() >= 4 and (left[..., 2] == 0.0).all()
    assert (right[..., 2] > 0.0).sum() >= 4 and (right[..., 0] == 0.0).all()
    assert renderer.geometry.spheres.to_object.shape == (1, 4, 4)  # one frame, not one each
