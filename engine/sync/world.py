"""Blender world -> tracer World (background radiance and the ambient term Ia)."""

from __future__ import annotations

from ..tracer.scene import World
from .convert import rgb
from .shader_values import input_value


def background_radiance(world, notes: list[str]) -> tuple[float, float, float]:
    """Radiance (W/(m^2 sr) per channel) of the world: its Background node's Color x
    Strength, or ``world.color`` without a node tree; black without a world (as Cycles)."""
    if world is None:
        return (0.0, 0.0, 0.0)
    tree = world.node_tree
    output = tree.get_output_node("CYCLES") if tree is not None else None
    if output is None:
        return rgb(world.color)
    surface = output.inputs.get("Surface")
    if surface is None or not surface.is_linked:
        return (0.0, 0.0, 0.0)
    node = surface.links[0].from_node
    if node.bl_idname != "ShaderNodeBackground":
        notes.append(f"world '{world.name}': {node.bl_idname} approximated by the world colour")
        return rgb(world.color)
    color = input_value(node, "Color", notes, owner=f"world '{world.name}'")
    strength = input_value(node, "Strength", notes, owner=f"world '{world.name}'")
    return (color[0] * strength, color[1] * strength, color[2] * strength)


def lights_diffuse(world) -> bool:
    """Whether the world lights diffuse surfaces (Cycles' world diffuse ray visibility)."""
    visibility = getattr(world, "cycles_visibility", None)
    return bool(getattr(visibility, "diffuse", True))


def sync_world(world, film_transparent: bool, ambient_factor: float, notes: list[str]) -> World:
    """The tracer world; the ambient term is the background radiance x ``ambient_factor``,
    zero when the world's diffuse ray visibility is off."""
    background = background_radiance(world, notes)
    scale = ambient_factor if world is None or lights_diffuse(world) else 0.0
    return World(
        background=background,
        ambient=(background[0] * scale, background[1] * scale, background[2] * scale),
        camera_sees_background=not film_transparent,
    )
