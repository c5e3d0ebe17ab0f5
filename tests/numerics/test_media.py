"""Issue 4, case 8: index-matched and inverted media, nested dielectrics, camera inside glass.

Every case renders through the Renderer and reads the answer off the image. Scenes are
built so that a pixel's value is a closed form computed here: emissive markers on a black
world, markers hidden from mirror rays (``visible_to_glossy = False``) so that only the
transmitted path reaches them, and ``max_depth`` cutting paths after a known number of
interfaces. Fresnel reflectances in the expected values are written out in long double
(unpolarised (r_s^2 + r_p^2) / 2), not taken from the tracer.
"""

from __future__ import annotations

import functools
import itertools

import numpy as np
import pytest
import scenes
from numerics_support import ONE_8BIT_STEP, assert_finite, fraction_within, render_checked
from oracles import dielectric_reflectance
from scenes import (
    box_mesh,
    emissive,
    glass,
    grid_plane,
    look_at,
    materials,
    perspective_camera,
    perspective_pixel_directions,
    settings,
    world_directions,
)

from engine.tracer.scene import Camera, FresnelMode, Mesh, Projection, Scene, Spheres, World

AS_IF_ABSENT_FRACTION = 0.999  # pixels within 1/255 of the render without the ball (issue 4)
AS_IF_ABSENT_EXACT = 1e-6  # measured: the renders agree to float32 rounding everywhere
RING_TOLERANCE_PX = 1.0  # the TIR ring starts within this of the critical-angle pixel (issue 4)
NORMAL_INCIDENCE_TOLERANCE = 1e-4  # per-interface reflectance read off the image (notes s.7)
PIXEL_VALUE_TOLERANCE = 1e-6  # closed-form pixel values (float32 film, float64 tracer)
# Closed-form pixel values through the bubble: next to the ring (1 - F)^2 is steep, and the
# float32 origin of the refraction ray moves its exit angle a little (measured 1.5e-6; a
# wrong index of refraction would be off by > 1e-2).
BUBBLE_VALUE_TOLERANCE = 1e-5
EDGE_MARGIN = 1e-3  # predicted rays this close to a marker's edge are left out
GLASS, WATER, AIR = 1.5, 1.33, 1.0


def hidden_from_mirrors(mesh: Mesh) -> Mesh:
    """The mesh, seen by camera and refraction rays only."""
    mesh.visible_to_glossy = False
    return mesh


# --- (a) an ior = 1 ball is invisible ----------------------------------------------------------


def checker_floor(cells: int = 8, extent: float = 4.0) -> list[Mesh]:
    step = 2 * extent / cells
    return [
        grid_plane(
            -extent + ix * step,
            -extent + iy * step,
            -extent + (ix + 1) * step,
            -extent + (iy + 1) * step,
            material=(ix + iy) % 2,
        )
        for ix in range(cells)
        for iy in range(cells)
    ]


def checker_scene(ball: str | None, fresnel: FresnelMode = FresnelMode.EXACT) -> Scene:
    """Lit checker floor with an alpha 0, ior 1 ball over it (or none); its shadow falls in view."""
    cam = perspective_camera(look_at((0.3, -5.0, 3.0), (0.0, 0.0, 0.0)), 40.0)
    mats = materials(
        {"ka": (0.9, 0.2, 0.1), "kd": (0.9, 0.2, 0.1)},
        {"ka": (0.1, 0.3, 0.9), "kd": (0.1, 0.3, 0.9)},
        glass(AIR, fresnel),
    )
    world = World(background=(0.0, 0.0, 0.0), ambient=(0.3, 0.3, 0.3))
    lights = [scenes.point_light((0.5, 0.8, 4.0), 200.0)]
    meshes = checker_floor()
    sph = None
    if ball == "analytic":
        sph = scenes.spheres([(0.0, 0.0, 1.0)], [1.0], [2])
    elif ball == "mesh":
        meshes.append(scenes.uv_sphere_mesh((0.0, 0.0, 1.0), 1.0, 32, 16, material=2))
    return scenes.scene(cam, mats, meshes, sph, lights=lights, world=world)


AS_IF_ABSENT_SIZE = 64


@functools.cache
def render_without_ball() -> np.ndarray:
    image, _ = render_checked(checker_scene(None), settings(AS_IF_ABSENT_SIZE, AS_IF_ABSENT_SIZE))
    return image.rgba


@pytest.mark.parametrize("fresnel", list(FresnelMode), ids=lambda m: m.name)
@pytest.mark.parametrize("kind", ["analytic", "mesh"])
def test_index_matched_ball_renders_as_if_absent(kind, fresnel):
    """>= 99.9 % of pixels within 1/255 of the render without the ball (and in fact every pixel
    within 1e-6): straight rays through it, no reflection, a shadow that lets all light by."""
    size = AS_IF_ABSENT_SIZE
    image, renderer = render_checked(checker_scene(kind, fresnel), settings(size, size))
    without = render_without_ball()
    assert renderer.stats.rays["refraction"] > 0.1 * size * size  # the ball is in the way
    within = fraction_within(image.rgba, without, ONE_8BIT_STEP)
    assert within >= AS_IF_ABSENT_FRACTION, f"only {within:.2%} of pixels within 1/255"
    worst = float(np.abs(image.rgba - without).max())
    assert worst <= AS_IF_ABSENT_EXACT, f"largest difference {worst:.3g}"


# --- (b) an air bubble in glass: total internal reflection from the critical angle -------------

BUBBLE_R = 1.0
RING_SIZE, RING_ORTHO = 128, 2.4  # the bubble spans 107 px
EMITTER_Z, BLOCK_TOP, BLOCK_BOTTOM, BLOCK_HALF = -2.0, 1.5, -3.0, 60.0


def glass_block(material: int) -> list[Mesh]:
    """A closed glass block whose top face is split into 2 m cells (small triangles keep
    Embree's float32 barycentrics, and so the rebuilt hit points, accurate)."""
    a = BLOCK_HALF
    box = box_mesh((-a, -a, BLOCK_BOTTOM), (a, a, BLOCK_TOP), material=material)
    keep = ~(box.vertices[box.triangles][:, :, 2] == BLOCK_TOP).all(axis=1)
    sides = Mesh(box.vertices, box.triangles[keep], box.material_ids[keep], name="block")
    top = grid_plane(-a, -a, a, a, BLOCK_TOP, cells=round(a), material=material, name="top")
    return [sides, top]


def bubble_scene(setup: str) -> Scene:
    """An air bubble (exact Fresnel) seen straight down by an orthographic camera, an emissive
    floor below it; both hidden from mirror rays, so a pixel is exactly the light transmitted
    through the bubble. ``block``: the camera looks into a glass block (top face at normal
    incidence); ``camera-in-glass``: no block, ``Camera.media = (1.5,)``; ``inside-glass-ball``:
    camera, bubble and floor inside a glass ball (hidden from mirror rays), the camera's medium
    found by the renderer."""
    mats = materials(
        glass(AIR, FresnelMode.EXACT), emissive((1.0, 1.0, 1.0)), glass(GLASS, FresnelMode.EXACT)
    )
    a = BLOCK_HALF - 1.0  # inside the block: light leaving through its sides never meets it
    meshes = [hidden_from_mirrors(grid_plane(-a, -a, a, a, EMITTER_Z, material=1))]
    cam = scenes.ortho_down((0.0, 0.0), 5.0, RING_ORTHO, clip_end=100.0)
    centers, radii = [(0.0, 0.0, 0.0)], [BUBBLE_R]
    if setup == "block":
        meshes += glass_block(material=2)
    elif setup == "camera-in-glass":
        cam.media = (GLASS,)
    else:
        centers, radii = [*centers, (0.0, 0.0, 0.0)], [*radii, 50.0]
    n = len(radii)
    balls = Spheres(
        np.array(centers),
        np.array(radii),
        np.array([0, 2][:n], np.int32),
        visible_to_glossy=np.zeros(n, bool),
    )
    return scenes.scene(cam, mats, meshes, balls)


def bubble_pixel_values(setup: str, rho: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Closed-form pixel values at distance rho from the axis, and where they apply.

    Inside the bubble's disc: T_top (1 - F_in)(1 - F_out), with sin(theta) = rho / R, F_in at
    theta from glass into air and F_out at theta_t from air back into glass; 0 beyond the
    critical angle. Outside: T_top. Not applicable where the ray leaving the bubble is bent
    by 80 deg or more (it may not reach the floor; within 0.1 deg of the critical angle).
    """
    top = 1.0 - dielectric_reflectance(1.0, AIR, GLASS) if setup == "block" else 1.0
    s = np.clip(rho / BUBBLE_R, 0.0, 1.0)
    theta = np.arcsin(s)
    sin_t = np.minimum(GLASS / AIR * s, 1.0)
    theta_t = np.arcsin(sin_t)
    f_in = dielectric_reflectance(np.cos(theta), GLASS, AIR)
    f_out = dielectric_reflectance(np.sqrt(1.0 - sin_t**2), AIR, GLASS)
    inside = rho < BUBBLE_R
    value = np.where(inside, top * (1.0 - f_in) * (1.0 - f_out), top)
    tir = GLASS * s >= AIR
    applies = ~inside | tir | (2.0 * (theta_t - theta) < np.radians(80.0))
    return value, applies


@pytest.mark.parametrize("setup", ["block", "camera-in-glass", "inside-glass-ball"])
def test_air_bubble_in_glass_shows_total_internal_reflection_from_the_critical_angle(setup):
    """The bubble's TIR ring starts at rho = R sin(theta_c) = R / 1.5 within 1 px (no light
    from there to the rim, some everywhere inside), and every pixel clear of the ring edge
    (1 px) and of the rim (1e-3 R) equals the closed form within 1e-5."""
    size = RING_SIZE
    image, _ = render_checked(bubble_scene(setup), settings(size, size))
    got = image.rgba[..., 0].astype(np.float64)
    px = RING_ORTHO / size
    x, y = scenes.ortho_pixel_offsets(size, size, RING_ORTHO)
    rho = np.hypot(x, y)
    ring = BUBBLE_R * AIR / GLASS  # sin(theta_c) = 1 / 1.5
    disc = rho < BUBBLE_R * (1.0 - EDGE_MARGIN)
    dark = disc & (got == 0.0)
    lit = disc & (got > 0.0)
    assert dark.sum() > 200 and lit.sum() > 200
    first_dark, last_lit = rho[dark].min(), rho[lit].max()
    assert abs(first_dark - ring) <= RING_TOLERANCE_PX * px, (
        f"ring starts at {first_dark / px:.2f} px, expected {ring / px:.2f} px"
    )
    assert abs(last_lit - ring) <= RING_TOLERANCE_PX * px, (
        f"light up to {last_lit / px:.2f} px, expected {ring / px:.2f} px"
    )
    want, applies = bubble_pixel_values(setup, rho)
    clear = applies & (np.abs(rho - ring) > px) & (np.abs(rho - BUBBLE_R) > EDGE_MARGIN)
    np.testing.assert_allclose(got[clear], want[clear], rtol=0, atol=BUBBLE_VALUE_TOLERANCE)
    assert (image.rgba[..., 1:3] == image.rgba[..., :1]).all()  # white light stays white


# --- (c) nested dielectrics ---------------------------------------------------------------------

SHELLS = ((1.0, GLASS), (0.7, WATER), (0.4, AIR))  # (radius, ior) from the outside in


def nested_scene(
    fresnel: FresnelMode, kind: str = "analytic", camera: Camera | None = None
) -> Scene:
    """Concentric glass, water and air balls; the world radiance is 1, so escaping light counts."""
    mats = materials(*(glass(ior, fresnel) for _, ior in SHELLS), scenes.diffuse((0.6, 0.6, 0.6)))
    if kind == "analytic":
        sph = scenes.spheres(np.zeros((3, 3)), [r for r, _ in SHELLS], [0, 1, 2])
        meshes = []
    else:
        sph = None
        meshes = [
            scenes.uv_sphere_mesh((0.0, 0.0, 0.0), r, 48, 24, material=i)
            for i, (r, _) in enumerate(SHELLS)
        ]
    if camera is None:
        camera = scenes.ortho_down((0.0, 0.0), 5.0, 0.3, clip_end=100.0)
    world = World(background=(1.0, 1.0, 1.0), ambient=(0.0, 0.0, 0.0))
    return scenes.scene(camera, mats, meshes, sph, world=world)


def axial_pixel(fresnel: FresnelMode, max_depth: int) -> float:
    """The pixel whose ray runs down the common axis (3 x 3 orthographic image, centre)."""
    image, _ = render_checked(nested_scene(fresnel), settings(3, 3, max_depth=max_depth))
    return float(image.rgba[1, 1, 0])


@pytest.mark.parametrize("fresnel", [FresnelMode.EXACT, FresnelMode.SCHLICK], ids=lambda m: m.name)
def test_nested_dielectrics_reflect_each_interface_with_its_relative_index(fresnel):
    """Down the axis every interface is hit at normal incidence. With the world's radiance 1,
    max_depth 1 counts only light reflected by the glass surface (R1); 3 adds the path reflected
    at glass/water (T1^2 R2); 5 adds water/air (T1^2 T2^2 R3). Read off the image, R1, R2, R3
    are ((n1 - n2) / (n1 + n2))^2 of 1 | 1.5, 1.5 | 1.33 and 1.33 | 1, within 1e-4."""
    p1, p3, p5 = (axial_pixel(fresnel, d) for d in (1, 3, 5))
    r1 = p1
    r2 = (p3 - p1) / (1.0 - r1) ** 2
    r3 = (p5 - p3) / ((1.0 - r1) ** 2 * (1.0 - r2) ** 2)
    indices = [AIR] + [ior for _, ior in SHELLS]
    want = [((a - b) / (a + b)) ** 2 for a, b in itertools.pairwise(indices)]
    np.testing.assert_allclose(want, [0.04, 0.0036085, 0.0200593], atol=1e-7)
    np.testing.assert_allclose([r1, r2, r3], want, rtol=0, atol=NORMAL_INCIDENCE_TOLERANCE)


@pytest.mark.parametrize("kind", ["analytic", "mesh"])
def test_nested_dielectrics_render_without_nan(kind):
    """Glass | water | air balls over a lit floor, full depth, every Fresnel path: finite."""
    camera = perspective_camera(look_at((0.5, -3.5, 1.8), (0.0, 0.0, 0.0)), 35.0)
    sc = nested_scene(FresnelMode.EXACT, kind, camera)
    sc.meshes.append(grid_plane(-5, -5, 5, 5, -1.0, material=3))
    sc.lights = [scenes.point_light((1.0, -1.0, 4.0), 300.0)]
    _, renderer = render_checked(sc, settings(32, 32, max_depth=10))
    assert renderer.stats.rays["refraction"] > 3 * 32 * 32 * 0.25


# --- (d) camera inside glass --------------------------------------------------------------------

MARKER_Z, MARKER_HALF = 3.0, 2.0
# Off-centre (0.75 r from the centre), so part of the wall is met beyond the critical angle.
INSIDE_EYE = np.array([0.05, -0.75, 0.0])


def camera_in_ball_scene(media: tuple[float, ...] | None) -> Scene:
    """Camera inside a glass ball (r = 1) looking up at an emissive square beyond its wall."""
    cam = Camera(
        look_at(INSIDE_EYE, INSIDE_EYE + (0.0, 0.0, 1.0), up=(0.0, 1.0, 0.0)),
        projection=Projection.PERSPECTIVE,
        lens_mm=14.0,
        sensor_width_mm=36.0,
        clip_start=0.01,
        media=media,
    )
    mats = materials(glass(GLASS, FresnelMode.EXACT), emissive((1.0, 1.0, 1.0)))
    a = MARKER_HALF
    marker = hidden_from_mirrors(grid_plane(-a, -a, a, a, MARKER_Z, material=1))
    return scenes.scene(cam, mats, [marker], scenes.spheres([(0.0, 0.0, 0.0)], [1.0], [0]))


def through_the_wall(directions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(pixel value, clear, tir) of rays from INSIDE_EYE: 1 - F(1.5 -> 1) where the refracted
    ray meets the marker, else 0; float64, Snell with n_v = 1.5 at the ball's wall."""
    o = INSIDE_EYE
    b = directions @ o
    t = -b + np.sqrt(b * b - (o @ o - 1.0))  # the far root: the camera is inside
    n = o + t[:, None] * directions  # outward unit normal of the unit ball
    cos_i = np.sum(directions * n, axis=1)
    eta = GLASS / AIR
    sin2_t = eta**2 * (1.0 - cos_i**2)
    tir = sin2_t >= 1.0
    cos_t = np.sqrt(np.clip(1.0 - sin2_t, 0.0, 1.0))
    w = eta * directions + (cos_t - eta * cos_i)[:, None] * n
    s = (MARKER_Z - n[:, 2]) / np.where(w[:, 2] > 0, w[:, 2], 1.0)
    q = n + s[:, None] * w
    edge = MARKER_HALF - np.abs(q[:, :2]).max(axis=1)
    hits = ~tir & (w[:, 2] > 0) & (edge > 0)
    value = np.where(hits, 1.0 - dielectric_reflectance(cos_i, GLASS, AIR), 0.0)
    clear = tir | (w[:, 2] <= 0) | (np.abs(edge) > EDGE_MARGIN)
    return value, clear & (np.abs(sin2_t - 1.0) > 1e-9), tir


@pytest.mark.parametrize("media", [(GLASS,), None, ()], ids=["given", "found", "air"])
def test_camera_inside_glass_sees_through_the_wall_with_eta_1_5(media):
    """Camera in a glass ball, ``max_depth = 1``: a pixel is (1 - F) of the marker exactly where
    Snell with n_v = 1.5 sends its ray through the wall, 0 elsewhere (incl. the TIR ring), within
    1e-6; with the camera's medium given, found by the renderer, or even wrongly given as air
    (the wall, hit from inside, leaves glass whatever the stack says)."""
    w = h = 64
    sc = camera_in_ball_scene(media)
    image, _ = render_checked(sc, settings(w, h, max_depth=1))
    got = image.rgba[..., 0].astype(np.float64).reshape(-1)
    d = world_directions(sc.camera.matrix, perspective_pixel_directions(w, h, 14.0, 36.0))
    want, clear, tir = through_the_wall(d.reshape(-1, 3))
    assert_finite(want)
    assert (clear & (want > 0.0)).sum() > 200 and (clear & tir).sum() > 1000
    np.testing.assert_allclose(got[clear], want[clear], rtol=0, atol=PIXEL_VALUE_TOLERANCE)


# --- (d) the camera's starting medium is found in the scene ----------------------------------


def nested_around_camera(kind: str, media: tuple[float, ...] | None = None) -> Scene:
    """Water (r = 1) inside glass (r = 2), both centred on the camera, which looks up at an
    emissive square hidden from mirror rays; ``kind`` says how the balls are modelled."""
    eye = np.array([0.3, -0.2, 0.1])
    cam = perspective_camera(look_at(eye, eye + (0.0, 0.0, 1.0), up=(0.0, 1.0, 0.0)), 35.0)
    cam.clip_start, cam.media = 0.01, media
    mats = materials(
        glass(GLASS, FresnelMode.EXACT), glass(WATER, FresnelMode.EXACT), emissive((1.0, 1.0, 1.0))
    )
    marker = hidden_from_mirrors(grid_plane(-3.0, -3.0, 3.0, 3.0, 4.0, material=2))
    marker.vertices = marker.vertices + eye
    if kind == "analytic":
        return scenes.scene(cam, mats, [marker], scenes.spheres([eye, eye], [2.0, 1.0], [0, 1]))
    balls = [scenes.uv_sphere_mesh((0, 0, 0), r, 32, 16, material=m) for r, m in ((2, 0), (1, 1))]
    if kind == "mesh":
        balls = [scenes.moved(b, scenes.translation(eye)) for b in balls]
    else:  # "instanced": object-space balls placed by their object matrix
        for b in balls:
            b.instances = scenes.translation(eye)[None]
    return scenes.scene(cam, mats, [marker, *balls])


@pytest.mark.parametrize("kind", ["analytic", "mesh", "instanced"])
def test_camera_inside_water_inside_glass_starts_in_both_media(kind):
    _, renderer = render_checked(nested_around_camera(kind), settings(8, 8))
    assert renderer.camera_media == (GLASS, WATER)
    assert "camera inside media of ior 1.5, 1.33" in renderer.plan.summary()


def test_camera_at_the_centre_of_water_in_glass_sees_through_both_interfaces():
    """Every ray leaves the balls at normal incidence: a marker pixel is (1 - F(1.33 | 1.5))
    (1 - F(1.5 | 1)) within 1e-6 with the stack found in the scene, and wrong with air."""
    want = (1.0 - dielectric_reflectance(1.0, WATER, GLASS)) * (
        1.0 - dielectric_reflectance(1.0, GLASS, AIR)
    )
    found, _ = render_checked(nested_around_camera("analytic"), settings(16, 16, max_depth=2))
    got = found.rgba[..., 0].astype(np.float64)
    np.testing.assert_allclose(got, want, rtol=0, atol=PIXEL_VALUE_TOLERANCE)
    in_air, _ = render_checked(nested_around_camera("analytic", ()), settings(16, 16, max_depth=2))
    assert np.abs(in_air.rgba[..., 0] - want).min() > 1e-2  # water -> air, not water -> glass


def around_camera(what: str) -> Scene:
    eye = np.zeros(3)
    cam = perspective_camera(look_at(eye, (0.0, 0.0, 1.0), up=(0.0, 1.0, 0.0)), 35.0)
    mats = materials(glass(GLASS, FresnelMode.EXACT), scenes.diffuse())
    if what == "open_glass_box":  # a glass box without its top face: not a volume
        box = box_mesh((-1, -1, -1), (1, 1, 1), material=0)
        keep = ~(box.vertices[box.triangles][:, :, 2] == 1.0).all(axis=1)
        meshes = [Mesh(box.vertices, box.triangles[keep], box.material_ids[keep])]
    elif what == "glass_pane":
        meshes = [grid_plane(-1, -1, 1, 1, 0.5, material=0)]
    elif what == "opaque_box":
        meshes = [box_mesh((-1, -1, -1), (1, 1, 1), material=1)]
    elif what == "hidden_glass_box":  # camera rays never meet it
        meshes = [box_mesh((-1, -1, -1), (1, 1, 1), material=0)]
        meshes[0].visible_to_camera = False
    elif what == "zero_scale_glass_box":  # an instance scaled to nothing bounds no volume
        meshes = [box_mesh((-1, -1, -1), (1, 1, 1), material=0)]
        meshes[0].instances = np.diag([1.0, 1.0, 0.0, 1.0])[None]
    elif what == "dropped_glass_sphere":  # a negative radius: the sphere is dropped
        return scenes.scene(cam, mats, [], scenes.spheres([eye], [-2.0], [0]))
    else:  # "glass_box_beside": a closed glass box that does not contain the camera
        meshes = [box_mesh((2, -1, -1), (4, 1, 1), material=0)]
    return scenes.scene(cam, mats, meshes)


@pytest.mark.parametrize(
    "what",
    [
        "open_glass_box",
        "glass_pane",
        "opaque_box",
        "hidden_glass_box",
        "zero_scale_glass_box",
        "dropped_glass_sphere",
        "glass_box_beside",
    ],
)
def test_camera_starts_in_air_unless_a_closed_transmissive_object_encloses_it(what):
    _, renderer = render_checked(around_camera(what), settings(8, 8))
    assert renderer.camera_media == ()


def block_with_inclusion(eye) -> Scene:
    """One mesh: a glass block (half size 2) holding a water inclusion (half size 0.5) as a
    second closed shell; the camera at ``eye`` looks along +Z."""
    eye = np.asarray(eye, np.float64)
    cam = perspective_camera(look_at(eye, eye + (0.0, 0.0, 1.0), up=(0.0, 1.0, 0.0)), 35.0)
    block = box_mesh((-2, -2, -2), (2, 2, 2), material=0)
    drop = box_mesh((-0.5, -0.5, -0.5), (0.5, 0.5, 0.5), material=1)
    mesh = Mesh(
        np.concatenate([block.vertices, drop.vertices]),
        np.concatenate([block.triangles, drop.triangles + len(block.vertices)]),
        np.concatenate([block.material_ids, drop.material_ids]),
    )
    mats = materials(glass(GLASS, FresnelMode.EXACT), glass(WATER, FresnelMode.EXACT))
    return scenes.scene(cam, mats, [mesh])


@pytest.mark.parametrize(
    ("eye", "media"),
    [((-1.0, -1.0, -1.0), (GLASS,)), ((0.1, 0.0, -0.1), (GLASS, WATER))],
    ids=["in_the_glass_facing_the_inclusion", "in_the_inclusion"],
)
def test_the_shells_of_one_mesh_nest_like_separate_objects(eye, media):
    _, renderer = render_checked(block_with_inclusion(eye), settings(8, 8))
    assert renderer.camera_media == media


def flipped(mesh: Mesh) -> Mesh:
    """The mesh with its winding (and so its front side) reversed."""
    return Mesh(mesh.vertices, mesh.triangles[:, ::-1].copy(), mesh.material_ids)


def overlapping_around_camera(what: str) -> Scene:
    cam = perspective_camera(look_at((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), up=(0.0, 1.0, 0.0)), 35.0)
    mats = materials(glass(GLASS, FresnelMode.EXACT), glass(WATER, FresnelMode.EXACT))
    if what == "water_ball_through_the_glass_box_wall":  # the ball does not hold the camera
        box = box_mesh((-1, -1, -1), (1, 1, 1), material=0)
        return scenes.scene(cam, mats, [box], scenes.spheres([(0.2, 0.3, 1.0)], [0.6], [1]))
    # "water_in_a_glass_shell": the water fills the shell's hollow, walls coincident
    outer = box_mesh((-2, -2, -2), (2, 2, 2), material=0)
    hollow = flipped(box_mesh((-1, -1, -1), (1, 1, 1), material=0))
    shell = Mesh(
        np.concatenate([outer.vertices, hollow.vertices]),
        np.concatenate([outer.triangles, hollow.triangles + len(outer.vertices)]),
        np.concatenate([outer.material_ids, hollow.material_ids]),
    )
    water = box_mesh((-1, -1, -1), (1, 1, 1), material=1)
    return scenes.scene(cam, mats, [shell, water])


@pytest.mark.parametrize(
    ("what", "media"),
    [("water_ball_through_the_glass_box_wall", (GLASS,)), ("water_in_a_glass_shell", (WATER,))],
)
def test_objects_that_overlap_or_touch_give_the_media_that_hold_the_camera(what, media):
    _, renderer = render_checked(overlapping_around_camera(what), settings(8, 8))
    assert renderer.camera_media == media
