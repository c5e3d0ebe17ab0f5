"""Blender world -> tracer World (background radiance, an environment map, the ambient Ia)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..tracer import sky
from ..tracer.irradiance import ambient_by_normal, split_sun
from ..tracer.scene import Light, LightType, World
from ..tracer.textures import (
    ImageTexture,
    SkyTexture,
    Texture,
    environment_mean,
    is_environment_map,
    leaves,
    through_nodes,
)
from .convert import rgb
from .shader_values import input_value, upstream
from .textures import ImageCache, TextureContext, color_texture, environment_texture

Color = tuple[float, float, float]


def background_radiance(
    world, notes: list[str], images: ImageCache
) -> tuple[Color, Texture | None]:
    """Radiance (W/(m^2 sr) per channel) of the world: its Background node's Color x
    Strength, or ``world.color`` without a node tree; black without a world (as Cycles).
    With an Environment Texture on the Color (or a graph of textures, read along the
    direction), the factor (Strength) its colour is multiplied by, and the texture."""
    if world is None:
        return (0.0, 0.0, 0.0), None
    tree = world.node_tree
    output = tree.get_output_node("CYCLES") if tree is not None else None
    if output is None:
        return rgb(world.color), None
    surface = output.inputs.get("Surface")
    source = None if surface is None else upstream(surface)
    if source is None or source.node is None:
        return (0.0, 0.0, 0.0), None
    node, groups = source.node, source.groups
    owner = f"world '{world.name}'"
    if node.bl_idname != "ShaderNodeBackground":
        notes.append(f"{owner}: {node.bl_idname} approximated by the world colour")
        return rgb(world.color), None
    strength = input_value(node, "Strength", notes, owner, groups)
    ctx = TextureContext(notes, owner, images, None, {})
    texture = environment_texture(node, "Color", ctx, groups)
    if texture is None:  # a graph of textures on the direction (a sky's gradient)
        ref = color_texture(node, "Color", ctx, groups)
        texture = None if ref is None else ref.texture
    if texture is not None:
        return (strength, strength, strength), texture
    color = input_value(node, "Color", notes, owner, groups)
    return (color[0] * strength, color[1] * strength, color[2] * strength), None


def sky_sun(world, texture: Texture | None, strength: float, notes: list[str]) -> Light | None:
    """The sun's disc of the world's Sky Texture (Single or Multiple Scattering, Sun Disc
    on) as a sun light of the disc's angular diameter: its irradiance and direction are the
    disc's as Cycles draws it (:func:`engine.tracer.sky.sun_disc_light`: only its part
    above the Earth's edge), through the colour nodes between the sky and the Background
    (``texture``, the world's), times Sun Intensity and the Background's ``strength``.
    None without such a disc or with all of it below; a sky mixed with other textures
    loses its disc (noted)."""
    if texture is None:
        return None
    sources = leaves(texture)
    skies = [leaf for leaf in sources if isinstance(leaf, SkyTexture)]
    if not skies or skies[0].sun is None:
        return None
    if len(sources) > 1:
        notes.append(
            f"world '{world.name}': the sky's sun disc, mixed with other textures, is dropped"
        )
        return None
    sky_texture = skies[0]
    disc = sky_texture.sun
    through = None if texture is sky_texture else (lambda light: through_nodes(texture, light))
    light = sky.sun_disc_light(sky_texture.table, disc.diameter, through)
    if light is None:
        return None
    irradiance, toward = light
    return _world_sun(
        world, irradiance * disc.intensity * strength, toward, disc.diameter, "sky sun"
    )


def _world_sun(world, irradiance: np.ndarray, toward: np.ndarray, diameter: float, kind: str):
    """The world's sun light: ``irradiance`` (3,) facing it from the unit world direction
    ``toward``, a disc of angular ``diameter`` (radians) seen as the world is seen."""
    matrix = np.eye(4)
    matrix[:3, :3] = _frame_around(toward)
    visibility = getattr(world, "cycles_visibility", None)
    sees = {k: bool(getattr(visibility, k, True)) for k in ("camera", "glossy", "transmission")}
    return Light(
        type=LightType.SUN,
        color=tuple(float(c) for c in irradiance),
        power_w=1.0,
        matrix=matrix,
        angle_rad=float(diameter),
        visible_to_camera=sees["camera"],
        visible_to_diffuse=lights_diffuse(world),
        visible_to_glossy=sees["glossy"],
        visible_to_transmission=sees["transmission"],
        name=f"{world.name} {kind}",
        of_world=True,
    )


def _frame_around(z: np.ndarray) -> np.ndarray:
    """(3, 3) a rotation whose third column is the unit vector ``z``."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z], axis=1)


def lights_diffuse(world) -> bool:
    """Whether the world lights diffuse surfaces (Cycles' world diffuse ray visibility)."""
    visibility = getattr(world, "cycles_visibility", None)
    return bool(getattr(visibility, "diffuse", True))


def sync_world(
    world,
    film_transparent: bool,
    ambient_factor: float,
    notes: list[str],
    images: ImageCache | None = None,
) -> World:
    """The tracer world; the ambient term is the background radiance (an environment map's
    mean over all directions, and how it changes with the normal) x ``ambient_factor``,
    zero when the world's diffuse ray visibility is off."""
    images = ImageCache() if images is None else images
    background, texture = background_radiance(world, notes, images)
    scale = ambient_factor if world is None or lights_diffuse(world) else 0.0
    if is_environment_map(texture):
        texture, map_sun, mean, by_normal = _derived_from_map(texture, images, scale != 0.0)
        sun = None
        if map_sun is not None:  # the map's sun as a light, the map without it
            irradiance = map_sun.irradiance * background[0]
            sun = _world_sun(world, irradiance, map_sun.toward, map_sun.diameter, "map sun")
    else:
        sun = sky_sun(world, texture, background[0], notes)
        mean = (1.0, 1.0, 1.0) if texture is None else tuple(environment_mean(texture).tolist())
        by_normal = None if texture is None or scale == 0.0 else ambient_by_normal(texture)
    return World(
        background=background,
        ambient=tuple(background[c] * mean[c] * scale for c in range(3)),
        camera_sees_background=not film_transparent,
        background_texture=texture,
        mist=mist_settings(world),
        ao_distance=ao_distance(world),
        sun=sun,
        ambient_by_normal=by_normal,
    )


MAPS_KEPT = 4  # environment maps whose derivations an image cache keeps


def _derived_from_map(texture: ImageTexture, images: ImageCache, ambient: bool) -> tuple:
    """(the map without its sun, its sun or None, its mean radiance (3,), its ambient light
    by the normal, or None when ``ambient`` is off) of an environment map, derived once per
    map, mapping and cache (``images`` keeps the pixels the key names alive)."""
    key = (
        id(texture.pixels),
        np.asarray(texture.mapping, np.float64).tobytes(),
        texture.srgb_encoded,
        ambient,
    )
    if key not in images.derived:
        while len(images.derived) >= MAPS_KEPT:
            images.derived.pop(next(iter(images.derived)))
        split = split_sun(texture)
        kept, map_sun = (texture, None) if split is None else split
        mean = tuple(environment_mean(kept).tolist())
        images.derived[key] = (kept, map_sun, mean, ambient_by_normal(kept) if ambient else None)
    kept, map_sun, mean, by_normal = images.derived[key]
    return replace(texture, pixels=kept.pixels), map_sun, mean, by_normal


def ao_distance(world) -> float:
    """The Ambient Occlusion pass's distance (World > Light Settings > Distance, m); 10 m
    without a world, Blender's default."""
    settings = getattr(world, "light_settings", None)
    return float(getattr(settings, "distance", 10.0)) if settings is not None else 10.0


# Blender's mist falloff -> the exponent of Cycles' mist pass
MIST_FALLOFF = {"QUADRATIC": 2.0, "LINEAR": 1.0, "INVERSE_QUADRATIC": 0.5}


# Cycles' mist without a world: from the camera over 100 m, linear
NO_WORLD_MIST = (0.0, 100.0, 1.0)


def mist_settings(world) -> tuple[float, float, float]:
    """The world's Mist Pass panel: start and depth (m) and the falloff's exponent."""
    mist = getattr(world, "mist_settings", None)
    if mist is None:
        return NO_WORLD_MIST
    return (float(mist.start), float(mist.depth), MIST_FALLOFF.get(mist.falloff, 2.0))


def scene_world(scene, notes: list[str], images: ImageCache | None = None) -> World:
    """The tracer world of a Blender scene: its world, under its film's transparency and
    Whitted's ambient factor (see :func:`sync_world`)."""
    return sync_world(
        scene.world,
        bool(scene.render.film_transparent),
        float(scene.whitted.ambient_factor),
        notes,
        images,
    )
