"""Blender lights -> tracer Lights, in Cycles' units.

Colour is Blender's colour x blackbody colour (when "Use Temperature" is on) x 2^exposure x
the Emission of the light's node tree.
A light with "Normalize" off is given the power that, normalised, emits the same
radiance: ``power x area``, with the area Cycles uses (``Light::area``).
"""

from __future__ import annotations

import math

import numpy as np

from ..tracer.scene import AreaShape, Light, LightType
from .convert import matrix, rgb
from .shader_values import active_output, socket_value, upstream

# Spreads below a degree render as a degree: a soft box that narrow is a beam Cycles also
# renders (a spread of 0 gave 3 % less light than 1 degree there, 64 samples), not nothing.
MIN_SPREAD_RAD = math.radians(1.0)
TYPES = {
    "POINT": LightType.POINT,
    "SPOT": LightType.SPOT,
    "SUN": LightType.SUN,
    "AREA": LightType.AREA,
}
SHAPES = {
    "SQUARE": AreaShape.SQUARE,
    "RECTANGLE": AreaShape.RECTANGLE,
    "DISK": AreaShape.DISK,
    "ELLIPSE": AreaShape.ELLIPSE,
}


def light_color(data, notes: list[str] | None = None) -> tuple[float, float, float]:
    """Linear RGB multiplier of the light's power: colour x temperature x 2^exposure x what
    its node tree emits (:func:`node_emission`)."""
    color = np.array(rgb(data.color))
    if getattr(data, "use_temperature", False):
        color = color * np.array(rgb(data.temperature_color))
    color = color * 2.0 ** float(getattr(data, "exposure", 0.0))
    color = color * node_emission(data, [] if notes is None else notes)
    return (float(color[0]), float(color[1]), float(color[2]))


def node_emission(data, notes: list[str]) -> np.ndarray:
    """(3,) what a light's node tree multiplies its colour by, as Cycles evaluates it: the
    Emission shader's Color x Strength on the Light Output (constants, or graphs of
    constants such as a Blackbody, folded); 0 with nothing on the output; 1 without a tree
    in use, or for a shader or texture read per direction (noted)."""
    output = active_output(data, uses_nodes=False)
    if output is None:
        return np.ones(3)
    up = upstream(output.inputs["Surface"])
    owner = f"light '{data.name}'"
    if up.node is None:
        return np.zeros(3)
    if up.node.bl_idname != "ShaderNodeEmission" or up.node.mute:
        notes.append(f"{owner}: {up.node.name} on its Light Output is not read")
        return np.ones(3)
    color = socket_value(up.node.inputs["Color"], notes, owner, up.groups)
    strength = socket_value(up.node.inputs["Strength"], notes, owner, up.groups)
    return np.array(color[:3], np.float64) * float(strength)


def cycles_area(data, world: np.ndarray) -> float:
    """The area Cycles divides a normalised light's power by (m^2; sun: solid-angle term)."""
    if data.type in ("POINT", "SPOT"):
        radius = float(data.shadow_soft_size)
        return 4.0 * math.pi * radius * radius if radius > 0.0 else 4.0
    if data.type == "SUN":
        half = float(data.angle) / 2.0
        return math.pi * math.sin(half) ** 2 if half > 0.0 else 1.0
    size_x = float(data.size)
    size_y = float(data.size_y) if data.shape in ("RECTANGLE", "ELLIPSE") else size_x
    area = np.linalg.norm(world[:3, 0]) * size_x * np.linalg.norm(world[:3, 1]) * size_y
    return float(area * (math.pi / 4.0 if data.shape in ("DISK", "ELLIPSE") else 1.0))


def sync_light(
    light_object, world: np.ndarray | None = None, notes: list[str] | None = None
) -> Light | None:
    """The tracer light for an evaluated light object; None for an unknown light type.

    ``world`` overrides the object's matrix (for instances), object-to-world, metres;
    settings the tracer does not simulate are appended to ``notes``.
    """
    data = light_object.data
    if data.type not in TYPES:
        return None
    if getattr(getattr(data, "cycles", None), "is_portal", False):
        return None  # a portal guides Cycles' sampling of the world: it emits nothing
    world = matrix(light_object.matrix_world) if world is None else world
    power = float(data.energy)
    if not getattr(data, "normalize", True):
        power *= cycles_area(data, world)
    is_area = data.type == "AREA"
    return Light(
        type=TYPES[data.type],
        color=light_color(data, notes),
        power_w=power,
        matrix=world,
        radius_m=0.0 if data.type in ("SUN", "AREA") else float(data.shadow_soft_size),
        angle_rad=float(data.angle) if data.type == "SUN" else 0.0,
        spot_size_rad=float(data.spot_size) if data.type == "SPOT" else math.pi / 4,
        spot_blend=float(data.spot_blend) if data.type == "SPOT" else 0.15,
        shape=SHAPES[data.shape] if is_area else AreaShape.SQUARE,
        size_x_m=float(data.size) if is_area else 1.0,
        size_y_m=float(data.size_y if data.shape in ("RECTANGLE", "ELLIPSE") else data.size)
        if is_area
        else 1.0,
        spread_rad=max(float(getattr(data, "spread", math.pi)), MIN_SPREAD_RAD)
        if is_area
        else math.pi,
        casts_shadows=bool(data.use_shadow),
        visible_to_camera=bool(getattr(light_object, "visible_camera", True)),
        visible_to_diffuse=bool(getattr(light_object, "visible_diffuse", True)),
        visible_to_glossy=bool(getattr(light_object, "visible_glossy", True)),
        visible_to_transmission=bool(getattr(light_object, "visible_transmission", True)),
        name=light_object.name,
    )
